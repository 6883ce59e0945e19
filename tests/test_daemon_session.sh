# A whole session on one connection, checked line by line: prepare, set-rate, subscribe,
# run + wait (data records and the finished event in order), get-stress/get-energy keys,
# ramp-shear, pause/resume, stop, parameters, help, quit, shutdown.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_session "$1"

dl_check "daemon starts" dl_start || dl_finish
dl_open a

# the reply's keys, exactly and in order (a protocol change must show up here)
keys_are() { [ "$(dl_keys "$DL_REPLY")" = "$1" ]; }
has_keys() {
    local k have
    have=" $(dl_keys "$DL_REPLY") "
    for k in $1; do dl_has "$have" " $k " || return 1; done
}
kv() { dl_kv "$DL_REPLY" "$1"; }
# float comparison with awk: near A B [TOL]
near() { awk -v a="$1" -v b="$2" -v t="${3:-1e-9}" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }
finite() { awk -v a="$1" 'BEGIN { exit !(a == a + 0 && a != "nan" && a != "inf" && a != "-inf") }'; }

dl_cmd a "status"
dl_check "status on a new daemon: state=empty" dl_prefix "$DL_REPLY" "ok state=empty "
dl_check "status keys" keys_are "state n phi L time strain gdot prog until amount done clients subscribers stalled waiters threads record record_samples busy queued_us step"
dl_check "status: one client, no subscribers" test "$(kv clients)/$(kv subscribers)" = "1/0"

dl_cmd a "set-n 300"
dl_check "set-n 300" test "$DL_REPLY" = "ok n=300 state=empty reset=1 stopped=0 step=0"
dl_cmd a "get-stress"
dl_check "get-stress before prepare: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "run steps=10"
dl_check "run before prepare: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "

dl_cmd a "prepare"
dl_check "prepare: ok n=300 ... state=ready step=0" \
    dl_prefix "$DL_REPLY" "ok n=300 phi=0.79000000000000004 L="
dl_check "prepare reply keys" keys_are "n phi L state reset stopped step"
dl_check "prepare: state=ready step=0" test "$(kv state)/$(kv step)" = "ready/0"

dl_cmd a "set-rate 0.02"
dl_check "set-rate 0.02 resets the statistics" test "$DL_REPLY" = "ok gdot=0.02 reset=1 step=0"
dl_cmd a "subscribe stress every=50"
dl_check "subscribe stress every=50" test "$DL_REPLY" = "ok stream=stress every=50 step=0"
dl_cmd a "run steps=200"
dl_check "run steps=200" \
    test "$DL_REPLY" = "ok prog=run until=steps amount=200 gdot=0.02 replaced=0 reset=0 step=0"
dl_cmd a "wait"
dl_check "wait: ok finished=1 ... step=200" dl_prefix "$DL_REPLY" "ok finished=1 time=2 strain="
dl_check "wait: step=200" test "$(kv step)" = 200
dl_check "before the wait reply: 4 records and the finished event" test "${#DL_ASYNC[@]}" = 5
steps=
for l in "${DL_ASYNC[@]:0:4}"; do steps="$steps $(dl_kv "$l" step)"; done
dl_check "records at steps 50 100 150 200, in order" test "$steps" = " 50 100 150 200"
dl_check "record keys" test "$(dl_keys "${DL_ASYNC[0]}")" = "step time strain gdot sxy p n1"
dl_check "records are 'data stress'" dl_prefix "${DL_ASYNC[3]}" "data stress step=200 "
dl_check "event finished after the last record" \
    dl_prefix "${DL_ASYNC[4]}" "event finished step=200 time=2 strain="
dl_check "event finished says prog=run" dl_has "${DL_ASYNC[4]}" " prog=run"
rec200=${DL_ASYNC[3]}

dl_cmd a "get-stress"
dl_check "get-stress: ok" dl_prefix "$DL_REPLY" "ok sxy="
dl_check "get-stress has the required keys" \
    has_keys "sxy sxy_err p p_err eta mu_eff samples strain step sxy_now p_now n1 n1_err rate rate_err block steady"
dl_check "get-stress: 200 samples at step 200" test "$(kv samples)/$(kv step)" = "200/200"
dl_check "get-stress: strain window 0.04" near "$(kv strain)" 0.04
dl_check "get-stress: mean rate 0.02" near "$(kv rate)" 0.02 1e-12
dl_check "get-stress: sxy finite" finite "$(kv sxy)"
dl_check "get-stress: sxy_now = last record's sxy" \
    test "$(kv sxy_now)" = "$(dl_kv "$rec200" sxy)"
dl_cmd a "get-energy"
dl_check "get-energy has the required keys" \
    has_keys "ekin erot eel etot power power_err diss_drag diss_drag_err diss_dashpot diss_dashpot_err diss_fric diss_fric_err step"
dl_check "get-energy: etot = ekin+erot+eel" \
    near "$(kv etot)" "$(awk -v a="$(kv ekin)" -v b="$(kv erot)" -v c="$(kv eel)" 'BEGIN{printf "%.17g", a+b+c}')" 1e-12

dl_cmd a "ramp-shear 0.01 0.05 steps=100000000 log"
kramp=$(kv step)
dl_cmd a "set-rate 0.1"
dl_check "set-rate during a ramp: err busy" dl_prefix "$DL_REPLY" "err busy "
dl_cmd a "stop"
dl_check "stop the long ramp" dl_prefix "$DL_REPLY" "ok stopped=1 state=ready "
dl_check "stopping says event stopped ... cause=stop" dl_has "${DL_ASYNC[*]}" " cause=stop"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.02"
dl_cmd a "run steps=200"
dl_cmd a "wait"
dl_check "prepared again and ran to step 200" test "$(kv step)" = 200
dl_cmd a "ramp-shear 0.01 0.05 steps=100 log"
dl_check "ramp-shear: ok prog=ramp" \
    test "$DL_REPLY" = "ok prog=ramp from=0.01 to=0.050000000000000003 mode=log until=steps amount=100 replaced=0 reset=1 step=200"
dl_cmd a "wait"
dl_check "wait for the ramp: finished=1 step=300" test "$(kv finished)/$(kv step)" = "1/300"
dl_check "ramp: records at 250 and 300, then event finished prog=ramp" \
    test "$(dl_kv "${DL_ASYNC[0]}" step) $(dl_kv "${DL_ASYNC[1]}" step) $(dl_kv "${DL_ASYNC[2]}" prog)" = "250 300 ramp"
dl_check "the ramp ends at its final rate" test "$(dl_kv "${DL_ASYNC[2]}" gdot)" = 0.050000000000000003
dl_cmd a "status"
dl_check "status after the ramp: ready, gdot=0.05, 1 subscriber" \
    test "$(kv state)/$(kv gdot)/$(kv subscribers)" = "ready/0.050000000000000003/1"

dl_cmd a "run forever"
dl_check "run forever" dl_prefix "$DL_REPLY" "ok prog=run until=forever amount=0 "
dl_cmd a "pause"
dl_check "pause: state=paused" dl_prefix "$DL_REPLY" "ok state=paused step="
k1=$(kv step)
sleep 0.3
dl_cmd a "status"
dl_check "paused: the step does not move" test "$(kv state)/$(kv step)" = "paused/$k1"
dl_check "paused: status shows the programme" test "$(kv prog)/$(kv until)" = "run/forever"
dl_cmd a "wait"
dl_check "wait while paused: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "resume"
dl_check "resume: state=running" dl_prefix "$DL_REPLY" "ok state=running step="
moved=0
for i in $(seq 1 100); do
    dl_cmd a "status"
    if [ "$(kv step)" -gt "$k1" ]; then moved=1; break; fi
    sleep 0.05
done
dl_check "resumed: the step moves on" test $moved = 1
dl_cmd a "unsubscribe"
dl_check "unsubscribe: one stream ended" dl_prefix "$DL_REPLY" "ok unsubscribed=1 step="
dl_cmd a "stop"
dl_check "stop: ok stopped=1 state=ready" dl_prefix "$DL_REPLY" "ok stopped=1 state=ready step="
dl_check "stop: event stopped cause=stop came first" dl_async_has "event stopped "
dl_check "no data record after unsubscribe" ! dl_async_has "data "
kstop=$(kv step)
dl_cmd a "stop"
dl_check "stop without a programme: stopped=0" test "$DL_REPLY" = "ok stopped=0 state=ready step=$kstop"
dl_cmd a "wait"
dl_check "wait without a programme answers at once" dl_prefix "$DL_REPLY" "ok finished=1 "

dl_cmd a "reset-stats"
dl_check "reset-stats" test "$DL_REPLY" = "ok reset=1 step=$kstop"
dl_cmd a "get-stress"
dl_check "after reset-stats: samples=0, no sxy and no nan (means of nothing are left out)" \
    bash -c '[ "$1" = 0 ] && [[ " $2 " != *" sxy="* && " $2 " != *"=nan "* ]]' _ "$(kv samples)" "$DL_REPLY"
dl_cmd a "run strain=0.005"
dl_cmd a "wait"
dl_check "run strain=0.005 finishes" test "$(kv finished)" = 1
dl_cmd a "get-stress"
dl_check "strain window of the run is 0.005 (one step's tolerance)" near "$(kv strain)" 0.005 0.0006

dl_cmd a "get-param dt"
dl_check "get-param dt" test "$DL_REPLY" = "ok dt=0.01 step=$(kv step)"
dl_cmd a "set-param dt=0.005 mu=0.5"
dl_check "set-param dt=0.005 mu=0.5" dl_prefix "$DL_REPLY" "ok dt=0.0050000000000000001 mu=0.5 state=ready reset=1 stopped=0 step="
dl_cmd a "get-param"
dl_check "get-param: every parameter" \
    keys_are "n phi r_small r_large frac_large density kn gn kt gt mu zeta dt skin inertia seed mass dashpot arm coulomb veval lees spring preset step"
dl_check "get-param: the new values" test "$(kv dt)/$(kv mu)/$(kv mass)" = "0.0050000000000000001/0.5/disc"
dl_cmd a "set-param seed=7"
dl_check "set-param seed=7 empties the sample" dl_prefix "$DL_REPLY" "ok seed=7 state=empty reset=1"

# ---- an instability: event, state, refusals, recovery ----
dl_cmd a "prepare"
dl_cmd a "set-rate 1"
dl_cmd a "set-param dt=0.5"
dl_check "dt=0.5: warning=dt_above_advised" dl_has "$DL_REPLY" " warning=dt_above_advised dt_advised="
dl_check "dt_advised is 0.197 at the paper's parameters" near "$(kv dt_advised)" 0.1969 1e-3
dl_cmd a "set-param dt=0.15"
dl_check "dt=0.15: no warning" ! dl_has "$DL_REPLY" "warning="
dl_cmd a "set-param veval=half"
dl_check "dt=0.15 with veval=half (first order): warning, dt_advised a fifth" \
    near "$(kv dt_advised)" 0.03937 1e-3
dl_cmd a "set-param veval=predict dt=0.5"
dl_cmd a "run steps=1000"
dl_cmd a "wait"
dl_check "an absurd dt: the wait is answered err unstable" dl_prefix "$DL_REPLY" "err unstable "
dl_check "event unstable came first, with step= and reason=" \
    test -n "$(printf '%s\n' "${DL_ASYNC[@]}" | grep '^event unstable step=[0-9]* .* reason=[^ ]*$')"
dl_cmd a "status"
dl_check "status: state=unstable with the programme kept" test "$(kv state)/$(kv prog)" = "unstable/run"
dl_check "status: reason= given" test -n "$(kv reason)"
ku=$(kv step)
dl_cmd a "run steps=10"
dl_check "run on an unstable sample: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "resume"
dl_check "resume on an unstable sample: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "wait"
dl_check "wait on an unstable sample: err unstable" dl_prefix "$DL_REPLY" "err unstable "
dl_cmd a "get-param dt"
dl_check "the unstable sample still answers at the same step" test "$DL_REPLY" = "ok dt=0.5 step=$ku"
dl_cmd a "set-param dt=0.01"
dl_check "set-param dt clears it: state=paused (programme kept)" dl_prefix "$DL_REPLY" "ok dt=0.01 state=paused "
dl_cmd a "stop"
dl_cmd a "prepare"
dl_check "prepare afterwards: ready at step 0" test "$(kv state)/$(kv step)" = "ready/0"

dl_cmd a "help"
ncmd=$(dl_kv "$DL_REPLY" lines)
dl_check "help: ok lines=K with K >= 20" test "${ncmd:-0}" -ge 20
dl_check "help: K lines read" test "${#DL_ROWS[@]}" = "$ncmd"
dl_check "help lines look like '# NAME USAGE -- HELP'" dl_prefix "${DL_ROWS[0]}" "# help [COMMAND] -- "
dl_cmd a "help run"
dl_check "help run" test "$DL_REPLY/${DL_ROWS[0]}" = "ok lines=1/# run strain=S|steps=K|time=T|forever -- start a programme at the current rate"

dl_cmd a "quit"
dl_check "quit: ok bye=1" dl_prefix "$DL_REPLY" "ok bye=1"
dl_check "quit: the daemon closes the connection" ! dl_recv a 10
dl_close a

dl_open b
dl_cmd b "status"
dl_check "a new connection after quit works (daemon unaffected)" dl_prefix "$DL_REPLY" "ok state=ready "
dl_cmd b "shutdown"
dl_check "shutdown: ok shutdown=1" dl_prefix "$DL_REPLY" "ok shutdown=1 "
dl_recv b 10
dl_check "shutdown: event shutdown follows" dl_prefix "$DL_LINE" "event shutdown "
dl_check "then the connection is closed" ! dl_recv b 10
dl_close b
dl_wait_exit 20
dl_check "daemon exits 0 after shutdown (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "socket removed" test ! -e "$DL_SOCK"
dl_check "no sanitizer report" dl_sanitizer_clean
dl_check "the log has the commands" grep -q "client [0-9]* > set-rate 0.02" "$DL_TMP/daemon.log"
dl_check "the log has the programme's end" grep -q "programme finished at step 200" "$DL_TMP/daemon.log"
dl_finish
