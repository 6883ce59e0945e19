# Connections that subscribe and do not read: the daemon stops taking their records at the
# source (`status` counts them as stalled=), and every record is still accounted for: the
# records a connection receives plus the n of its `event dropped` lines are exactly the
# records its subscriptions were due between `subscribe` and `unsubscribe`.
# (Speed is bench/stalled_readers.py's business, not this test's.)
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_stalled "$1"
dl_check "daemon starts" dl_start || dl_finish

dl_open p
dl_cmd p "set-n 100"
dl_cmd p "prepare"
dl_cmd p "set-rate 0.01"
dl_cmd p "run forever"
dl_check "a programme runs" dl_prefix "$DL_REPLY" "ok prog=run"

# three connections subscribed to every stream at every step, not reading
# (s1's three subscription steps are kept: each stream's records are due from the step after)
# s1's lines before a reply: records, and counts of dropped records
got=0
dropped=0
count_async() {
    local l
    for l in "${DL_ASYNC[@]}"; do
        case "$l" in
        "data "*) got=$((got + 1)) ;;
        "event dropped "*) dropped=$((dropped + $(dl_kv "$l" n))) ;;
        esac
    done
}
for n in s1 s2 s3; do
    dl_open $n
    for st in stress energy control; do
        dl_cmd $n "subscribe $st every=1"
        [ $n = s1 ] && SUB+=("$(dl_kv "$DL_REPLY" step)") && count_async
    done
done
dl_check "subscriptions accepted" dl_prefix "$DL_REPLY" "ok stream=control every=1"

stalled=0
for i in $(seq 1 200); do
    dl_cmd p status
    stalled=$(dl_kv "$DL_REPLY" stalled)
    [ "$stalled" = 3 ] && break
    sleep 0.1
done
dl_check "status counts the 3 connections that do not read as stalled (stalled=$stalled)" \
    test "$stalled" = 3
dl_check "status still has subscribers=3" test "$(dl_kv "$DL_REPLY" subscribers)" = 3

# s1 gives up its streams and reads everything: records + dropped = what was due
dl_send s1 "unsubscribe"
first=()
last=0
sub_steps=()
while dl_recv s1 30; do
    case "$DL_LINE" in
    "data "*) got=$((got + 1)) ;;
    "event dropped "*) dropped=$((dropped + $(dl_kv "$DL_LINE" n))) ;;
    "ok unsubscribed="*)
        last=$(dl_kv "$DL_LINE" step)
        break
        ;;
    esac
done
dl_check "s1: the unsubscribe reply came (step $last)" test "$last" -gt 0
dl_check "s1: records were dropped (n=$dropped) and some delivered ($got)" \
    test "$dropped" -gt 0 -a "$got" -gt 0
# a stream subscribed at step a (applied between steps a and a+1) is due at a+1..last, and
# every drop is told before the next line after it: the reply closes the account
due=$(((last - SUB[0]) + (last - SUB[1]) + (last - SUB[2])))
total=$((got + dropped))
dl_check "s1: delivered $got + dropped $dropped = $total = the records due ($due)" \
    test "$total" = "$due"

dl_cmd s1 status
dl_check "s1: nothing more on its way (no record, no count, before the next reply)" \
    test "${#DL_ASYNC[@]}" = 0
dl_cmd p status
dl_check "after s1 read up, 2 connections are stalled ($(dl_kv "$DL_REPLY" stalled))" \
    test "$(dl_kv "$DL_REPLY" stalled)" = 2
dl_check "and 2 subscribe" test "$(dl_kv "$DL_REPLY" subscribers)" = 2
dl_close s1
dl_close s2
dl_close s3
for i in $(seq 1 100); do # the daemon forgets a closed connection a moment later
    dl_cmd p status
    [ "$(dl_kv "$DL_REPLY" stalled)" = 0 ] && break
    sleep 0.05
done
dl_check "after they closed none is stalled" test "$(dl_kv "$DL_REPLY" stalled)" = 0
dl_cmd p stop
dl_stop
dl_finish
