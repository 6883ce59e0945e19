# Clients that do not read.  A subscriber that never reads while another client keeps
# working: the worker's commands are answered, the daemon's memory stays bounded, and the
# subscriber, once it reads again, gets `event dropped n=K`.  A client that floods commands
# without reading replies is throttled (not read) instead of growing the daemon's memory.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_slow "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }
# growth allowed over the idle daemon (its queues need about 2 MiB)
RSS_BOUND_KB=$(dl_rss_allowance $((32 * 1024)))

dl_check "daemon starts" dl_start || dl_finish
dl_open work
dl_cmd work "set-n 200"
dl_cmd work "prepare"
dl_cmd work "set-rate 0.05"
dl_cmd work "status"
rss0=$(dl_rss)
dl_note "RSS of the prepared daemon: $rss0 KiB"

# ---- a subscriber that never reads ----
dl_open slow
dl_cmd slow "subscribe stress every=1"
dl_check "slow client subscribes to stress every step" dl_prefix "$DL_REPLY" "ok stream=stress every=1 "
dl_cmd slow "subscribe energy every=1"
dl_check "and to energy every step" dl_prefix "$DL_REPLY" "ok stream=energy every=1 "
dl_cmd work "run forever"
dl_check "run forever" dl_prefix "$DL_REPLY" "ok prog=run "
# from here on nobody reads "slow": its socat blocks on the full FIFO, the socket fills up
answered=0
rssmax=0
step_prev=-1
moving=1
for i in $(seq 1 25); do
    sleep 0.2
    dl_cmd work "status" 20 && answered=$((answered + 1))
    s=$(kv step)
    subs=$(kv subscribers)
    [ -n "$s" ] && [ "$s" -gt "$step_prev" ] || moving=0
    step_prev=${s:-0}
    r=$(dl_rss)
    [ "${r:-0}" -gt "$rssmax" ] && rssmax=$r
    dl_cmd work "get-stress" 20 && answered=$((answered + 1))
done
dl_check "worker: all 50 commands answered while the subscriber stalls" test $answered = 50
dl_check "the run kept going meanwhile" test $moving = 1
dl_check "status still lists the stalled subscriber" test "$subs" = 1
dl_note "RSS peak while the subscriber stalls: $rssmax KiB (idle $rss0 KiB)"
dl_check "RSS growth stays below $RSS_BOUND_KB KiB" test $((rssmax - rss0)) -lt "$RSS_BOUND_KB"
dl_cmd work "pause"
dl_check "pause the run" dl_prefix "$DL_REPLY" "ok state=paused "

# the subscriber reads again: somewhere in its stream is `event dropped n=K`
got=$(timeout 60 grep -m1 -a '^event dropped n=' <&"${DL_R[slow]}")
k=${got#event dropped n=}
dl_check "the stalled subscriber gets 'event dropped n=K' ($got)" test -n "$got"
dl_check "K > 0" test "${k:-0}" -gt 0
dl_send slow "unsubscribe"
got=$(timeout 60 grep -m1 -a '^ok unsubscribed=' <&"${DL_R[slow]}")
dl_check "and its connection still works: unsubscribe answered" dl_prefix "$got" "ok unsubscribed=2 "
dl_close slow
dl_cmd work "status"
dl_check "no subscribers left" test "$(kv subscribers)" = 0

# ---- a client that floods commands and never reads a reply ----
yes help | head -c 20000000 >"$DL_TMP/hog.in" # 4 million commands
mkfifo "$DL_TMP/hog.out"
exec {hog_r}<>"$DL_TMP/hog.out" # held open, never read
(
    exec {hog_r}>&-
    for fd in "${DL_W[@]}" "${DL_R[@]}"; do eval "exec $fd>&-"; done
    exec socat -t 1 "UNIX-CONNECT:$DL_SOCK" - <"$DL_TMP/hog.in" >"$DL_TMP/hog.out" 2>/dev/null
) &
hog=$!
dl_cmd work "resume"
sleep 0.5
dl_cmd work "status"
flood_step0=$(kv step)
answered=0
rssmax=0
for i in $(seq 1 20); do
    sleep 0.2
    dl_cmd work "get-param seed" 20 && dl_prefix "$DL_REPLY" "ok seed=1 " && answered=$((answered + 1))
    r=$(dl_rss)
    [ "${r:-0}" -gt "$rssmax" ] && rssmax=$r
done
dl_check "worker answered while another client floods 'help' without reading" test $answered = 20
dl_note "RSS peak during the flood: $rssmax KiB"
dl_check "RSS growth during the flood stays below $RSS_BOUND_KB KiB" test $((rssmax - rss0)) -lt "$RSS_BOUND_KB"
dl_cmd work "status"
dl_check "the flooding client is connected (throttled, not dropped)" test "$(kv clients)" = 2
dl_check "the simulation is not starved by the flood (step $flood_step0 -> $(kv step))" \
    test "$(kv step)" -gt "$flood_step0"
{
    kill -KILL $hog
    wait $hog
} 2>/dev/null
exec {hog_r}>&-
ok=0
for i in $(seq 1 100); do
    dl_cmd work "status"
    [ "$(kv clients)" = 1 ] && ok=1 && break
    sleep 0.05
done
dl_check "after the flooder is killed: one client left" test $ok = 1
dl_check "the daemon is still running its programme" test "$(kv state)" = running
dl_cmd work "stop"
dl_close work
dl_stop
dl_finish
