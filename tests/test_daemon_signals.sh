# Signals: SIGHUP reopens the log (a moved log file gets a successor; the run and a
# recording go on), SIGUSR1/SIGUSR2/SIGXFSZ are ignored, and every catchable terminating
# signal ends in the clean shutdown of SIGTERM: `event shutdown` to every connection, a
# pending `wait` answered, the recording closed (its samples readable), the socket file
# removed, exit status 0.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_signals "$1"
H5LS=$(command -v h5ls)

# ---- SIGHUP: logrotate's convention ----
dl_check "daemon starts" dl_start || dl_finish
dl_open c
dl_cmd c "set-n 100"
dl_cmd c "prepare"
dl_cmd c "set-rate 0.01"
dl_cmd c "record start hup.h5 every=50"
dl_check "recording starts" dl_prefix "$DL_REPLY" "ok file=hup.h5"
dl_cmd c "run forever"
sleep 0.3
mv "$DL_TMP/daemon.log" "$DL_TMP/daemon.log.1"
kill -HUP "$DL_PID"
for i in $(seq 1 100); do
    [ -s "$DL_TMP/daemon.log" ] && break
    sleep 0.05
done
dl_check "after SIGHUP a new log file is there" test -s "$DL_TMP/daemon.log"
dl_check "it says the log was reopened" grep -q "SIGHUP received: log reopened" "$DL_TMP/daemon.log"
dl_cmd c status
s1=$(dl_kv "$DL_REPLY" record_samples)
sleep 0.3
dl_cmd c status
s2=$(dl_kv "$DL_REPLY" record_samples)
dl_check "the daemon runs on after SIGHUP (state=$(dl_kv "$DL_REPLY" state))" \
    test "$(dl_kv "$DL_REPLY" state)" = running
dl_check "and the recording goes on ($s1 -> $s2 samples)" test "${s2:-0}" -gt "${s1:-0}"
dl_check "new commands are logged to the new file" grep -q "client [0-9]* > status" "$DL_TMP/daemon.log"
dl_check "the old file kept the earlier lines" grep -q "record start hup.h5" "$DL_TMP/daemon.log.1"

# ---- SIGUSR1, SIGUSR2, SIGXFSZ: ignored ----
for sig in USR1 USR2 XFSZ; do
    kill -$sig "$DL_PID"
    sleep 0.1
    dl_cmd c status
    dl_check "SIGUSR/XFSZ: after SIG$sig the daemon answers and runs on" \
        test "$(dl_kv "$DL_REPLY" state)" = running
done
dl_close c
dl_stop

# ---- terminating signals: the clean end of SIGTERM ----
# a waiter gets its answer, a recording is closed, every connection hears event shutdown
for sig in INT TERM QUIT ALRM VTALRM PROF XCPU PWR IO RTMIN; do
    dl_check "SIG$sig: daemon starts" dl_start || dl_finish
    dl_open w
    dl_cmd w "set-n 100"
    dl_cmd w "prepare"
    dl_cmd w "set-rate 0.01"
    dl_cmd w "record start $sig.h5 every=100"
    dl_cmd w "run steps=1e12"
    dl_send w "wait"
    sleep 0.2
    kill -$sig "$DL_PID"
    shutdown_seen=0
    wait_answered=0
    while dl_recv w 20; do
        case "$DL_LINE" in
        "event shutdown "*) shutdown_seen=1 ;;
        "ok finished=0"*) wait_answered=1 ;;
        esac
    done
    dl_wait_exit 20
    dl_check "SIG$sig: the pending wait is answered finished=0" test $wait_answered = 1
    dl_check "SIG$sig: event shutdown reaches the connection" test $shutdown_seen = 1
    dl_check "SIG$sig: exit status 0 (got $DL_EXIT)" test "$DL_EXIT" = 0
    dl_check "SIG$sig: socket file removed" test ! -e "$DL_SOCK"
    dl_check "SIG$sig: the log says why it stopped" grep -q "SIG$sig.* received: stopping" "$DL_TMP/daemon.log"
    dl_check "SIG$sig: the recording was closed (logged)" \
        grep -q "recording $sig.h5 stopped (shutdown)" "$DL_TMP/daemon.log"
    if [ -n "$H5LS" ]; then
        dl_check "SIG$sig: the recording is a readable HDF5 file" \
            "$H5LS" -r "$DL_TMP/data/$sig.h5" >/dev/null
    fi
    dl_check "SIG$sig: no sanitizer report" dl_sanitizer_clean
    dl_close w
done
dl_finish
