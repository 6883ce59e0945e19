# Many clients: ten at once while a run goes on, replies complete and in order for each;
# a wait holds only its own connection; clients that vanish mid-stream cost nothing; a long
# pipeline of commands is answered in order; status latency during an N=4900 run (printed,
# not asserted: the machine is shared).
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_clients "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }

dl_check "daemon starts" dl_start || dl_finish
dl_open main
dl_cmd main "set-n 300"
dl_cmd main "prepare"
dl_cmd main "set-rate 0.02"
dl_cmd main "run forever"
dl_check "a run goes on" dl_prefix "$DL_REPLY" "ok prog=run until=forever"

# ---- ten one-shot clients at once, each several commands ----
cmds=("status" "get-param n" "get-stress" "help status" "subscribe stress every=100" "frobnicate" "get-energy" "status")
expect=("ok state=running " "ok n=300 " "ok sxy=" "ok lines=1" "ok stream=stress every=100 " "err unknown-command " "ok ekin=" "ok state=running ")
pids=()
for i in $(seq 1 10); do
    (printf '%s\n' "${cmds[@]}" | timeout 60 socat -t 60 - "UNIX-CONNECT:$DL_SOCK" >"$DL_TMP/one.$i") &
    pids+=($!)
done
for p in "${pids[@]}"; do wait "$p"; done
for i in $(seq 1 10); do
    # replies only: drop data/event lines and help's text lines
    mapfile -t got < <(grep -E '^(ok|err)' "$DL_TMP/one.$i")
    good=1
    [ "${#got[@]}" = "${#cmds[@]}" ] || good=0
    for j in "${!expect[@]}"; do dl_prefix "${got[$j]}" "${expect[$j]}" || good=0; done
    dl_check "one-shot client $i: ${#cmds[@]} replies, in order" test $good = 1
done

# ---- ten persistent clients, interleaved ----
for i in $(seq 1 10); do dl_open "p$i"; done
for i in $(seq 1 10); do dl_send "p$i" "get-param seed"; dl_send "p$i" "status"; done
allgood=1
for i in $(seq 1 10); do
    dl_reply "p$i"; r1=$DL_REPLY
    dl_reply "p$i"; r2=$DL_REPLY
    dl_prefix "$r1" "ok seed=1 step=" && dl_prefix "$r2" "ok state=running " || allgood=0
done
dl_check "ten open connections: each gets its two replies in order" test $allgood = 1
dl_cmd main "status"
dl_check "status counts 11 clients" test "$(kv clients)" = 11
for i in $(seq 1 10); do dl_close "p$i"; done

# ---- wait holds only its own connection ----
dl_open w
dl_send w "wait"
dl_send w "get-param n"
dl_cmd main "status"
dl_check "while another client waits, this one is served" test "$(kv state)" = running
dl_check "the waiter has no reply yet" ! dl_recv w 0.3
dl_cmd main "stop"
dl_check "stop the run" dl_prefix "$DL_REPLY" "ok stopped=1 "
dl_reply w
dl_check "the waiter gets ok finished=0 after stop" dl_prefix "$DL_REPLY" "ok finished=0 "
dl_check "event stopped came before it" dl_async_has "event stopped "
dl_reply w
dl_check "then its held command's reply" dl_prefix "$DL_REPLY" "ok n=300 "
dl_close w

# ---- clients that vanish mid-stream ----
dl_cmd main "run forever"
rss0=$(dl_rss)
for i in $(seq 1 20); do
    dl_open v
    dl_send v "subscribe stress every=1"
    dl_send v "subscribe energy every=1"
    sleep 0.05
    kill -KILL "${DL_P[v]}" # abrupt: the daemon sees a reset or EOF mid-stream
    dl_close v 2>/dev/null
done
ok=0
for i in $(seq 1 100); do
    dl_cmd main "status"
    if [ "$(kv subscribers)" = 0 ] && [ "$(kv clients)" = 1 ]; then ok=1; break; fi
    sleep 0.05
done
dl_check "20 subscribers vanished mid-stream: none left, one client" test $ok = 1
dl_check "the run goes on" test "$(kv state)" = running
rss1=$(dl_rss)
dl_note "RSS before/after the vanishing subscribers: ${rss0} KiB / ${rss1} KiB"
bound=$(dl_rss_allowance 16384)
dl_check "RSS grew by less than $bound KiB" test $((rss1 - rss0)) -lt "$bound"

# ---- a pipeline of 2000 commands in one write: all answered, in order ----
dl_cmd main "stop"
for i in $(seq 1 2000); do echo "get-param seed"; echo "frobnicate"; done >"$DL_TMP/pipe"
(timeout 120 socat -t 120 - "UNIX-CONNECT:$DL_SOCK" <"$DL_TMP/pipe" >"$DL_TMP/pipe.out")
n_ok=$(grep -c '^ok seed=1 ' "$DL_TMP/pipe.out")
n_err=$(grep -c '^err unknown-command ' "$DL_TMP/pipe.out")
dl_check "pipeline: 4000 replies ($n_ok ok, $n_err err)" test "$n_ok/$n_err" = 2000/2000
dl_check "pipeline: strictly alternating" \
    test "$(awk 'NR%2==1 && !/^ok seed/ {bad++} NR%2==0 && !/^err/ {bad++} END {print bad+0}' "$DL_TMP/pipe.out")" = 0

# ---- status latency while N=4900 runs (informational) ----
dl_cmd main "set-n 4900"
dl_cmd main "prepare" 120
dl_check "prepare N=4900" dl_prefix "$DL_REPLY" "ok n=4900 "
dl_cmd main "set-rate 0.01"
dl_cmd main "run forever"
dl_open lat
worst=0
total=0
qworst=0
qtotal=0
for i in $(seq 1 20); do
    t0=$(date +%s%N)
    dl_cmd lat "status"
    t1=$(date +%s%N)
    us=$(((t1 - t0) / 1000))
    total=$((total + us))
    [ $us -gt $worst ] && worst=$us
    q=$(kv queued_us)
    qtotal=$((qtotal + q))
    [ "$q" -gt "$qworst" ] && qworst=$q
    sleep 0.02
done
dl_check "status answered during the N=4900 run" test "$(kv state)" = running
dl_note "status during an N=4900 run: queued for the simulation thread mean $((qtotal / 20)) us, worst $qworst us"
dl_note "round trip incl. bash, socat and the scheduler: mean $((total / 20)) us, worst $worst us"
dl_cmd main "stop"
dl_close lat
dl_close main
dl_stop
dl_finish
