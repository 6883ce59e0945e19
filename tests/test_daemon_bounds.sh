# Resource bounds a user can set: --max-n (no sample above it, whichever command asks),
# --max-data-bytes (save and export-lammps refuse what would not fit, with err quota, and
# write nothing; a recording stops when the data directory reaches the quota), and a long
# command (prepare of a large sample) no longer keeps the other clients' `status` waiting:
# the loop answers it from the state before the command, saying busy=prepare.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_bounds "$1"

usage() { find "$DL_TMP/data" -type f -printf '%s\n' | awk '{ s += $1 } END { print s + 0 }'; }

# ---- --max-n ----
"$DL_BIN/rheod" --socket "$DL_SOCK" --max-n 0 2>/dev/null
dl_check "--max-n 0 is a bad command line (exit $?)" test $? = 2
dl_check "daemon starts (default --max-n)" dl_start || dl_finish
dl_open c
dl_cmd c "set-n 2e6"
dl_check "the default --max-n refuses set-n 2e6: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range"
dl_check "... naming the limit and the option" eval 'dl_has "$DL_REPLY" "1000000" && dl_has "$DL_REPLY" "--max-n"'
dl_cmd c "set-param n=2e6"
dl_check "set-param n=2e6 is refused the same way" dl_prefix "$DL_REPLY" "err out-of-range"
dl_cmd c "status"
dl_check "... and the sample is as it was (n=$(dl_kv "$DL_REPLY" n))" test "$(dl_kv "$DL_REPLY" n)" = 2500
dl_cmd c "set-n 1e6"
dl_check "set-n at the limit is fine" dl_prefix "$DL_REPLY" "ok n=1000000"

# ---- a long command does not block status ----
dl_cmd c "set-n 6e4"
dl_open b
dl_send c "prepare"
busy=
for i in $(seq 1 100); do
    dl_cmd b "status" 30
    busy=$(dl_kv "$DL_REPLY" busy)
    [ "$busy" = prepare ] && break
    [ "$(dl_kv "$DL_REPLY" state)" = ready ] && break # prepare was over before we asked
    sleep 0.05
done
dl_check "status while prepare runs is answered, saying busy=prepare (busy=$busy)" test "$busy" = prepare
dl_check "... with the state before it (state=$(dl_kv "$DL_REPLY" state))" \
    test "$(dl_kv "$DL_REPLY" state)" = empty
dl_reply c 120
dl_check "prepare then answers its own client" dl_prefix "$DL_REPLY" "ok n=60000"
dl_cmd b "status"
dl_check "afterwards status is the engine's again: busy=none, state=ready" \
    eval 'test "$(dl_kv "$DL_REPLY" busy)" = none -a "$(dl_kv "$DL_REPLY" state)" = ready'
dl_close b
dl_close c
dl_stop

dl_check "a daemon with --max-n 500 starts" dl_start --max-n 500 || dl_finish
dl_open c
dl_cmd c "set-n 501"
dl_check "--max-n 500: set-n 501 refused" dl_prefix "$DL_REPLY" "err out-of-range"
dl_cmd c "set-n 500"
dl_check "--max-n 500: set-n 500 accepted" dl_prefix "$DL_REPLY" "ok n=500"
dl_close c
dl_stop

# ---- --max-data-bytes ----
"$DL_BIN/rheod" --socket "$DL_SOCK" --max-data-bytes 12X 2>/dev/null
dl_check "--max-data-bytes 12X is a bad command line (exit $?)" test $? = 2
LIMIT=1048576
dl_check "a daemon with --max-data-bytes 1M starts" dl_start --max-data-bytes 1M || dl_finish
dl_open c
dl_cmd c "set-n 1000"
dl_cmd c "prepare"
refused=
for k in 1 2 3 4 5 6; do
    dl_cmd c "save ck$k.h5"
    if dl_prefix "$DL_REPLY" "err"; then
        refused=$k
        break
    fi
done
dl_check "saves are refused before the quota is passed (save $refused: ${DL_REPLY:0:60})" \
    eval 'test -n "$refused" && dl_prefix "$DL_REPLY" "err quota "'
dl_check "... the refused one wrote nothing" test ! -e "$DL_TMP/data/ck$refused.h5"
dl_check "... no temporary file left" test -z "$(find "$DL_TMP/data" -name '*.tmp.*')"
dl_check "... the data directory holds $(usage) <= $LIMIT bytes" test "$(usage)" -le $LIMIT
for k in 1 2 3 4 5 6; do
    dl_cmd c "export-lammps e$k.data"
    dl_prefix "$DL_REPLY" "err" && break
done
dl_check "export-lammps is refused the same way (${DL_REPLY:0:40})" dl_prefix "$DL_REPLY" "err quota "
dl_check "... and the quota still holds ($(usage) bytes)" test "$(usage)" -le $LIMIT
rm -f "$DL_TMP/data"/ck*.h5 "$DL_TMP/data"/e*.data
dl_cmd c "record start r.h5 every=1 what=all"
dl_check "with room again, a recording starts" dl_prefix "$DL_REPLY" "ok file=r.h5"
dl_cmd c "set-rate 0.01"
dl_cmd c "run steps=1e6"
ev=
for i in $(seq 1 2000); do
    dl_recv c 30 || break
    case "$DL_LINE" in "event record-stopped "*)
        ev=$DL_LINE
        break
        ;;
    esac
done
dl_check "the recording stops at the quota: '${ev:0:100}'" dl_has "$ev" "quota"
dl_cmd c "status"
dl_check "... status says record=none" test "$(dl_kv "$DL_REPLY" record)" = none
dl_note "the data directory holds $(usage) bytes after the recording stopped (quota $LIMIT)"
dl_check "... it passed the quota by less than a quarter: $(usage) < 5/4 x $LIMIT" \
    test "$(usage)" -lt $((5 * LIMIT / 4))
dl_cmd c "stop"
dl_cmd c "record start r2.h5"
dl_check "a new recording is refused while the directory is full: err quota" \
    dl_prefix "$DL_REPLY" "err quota "
dl_close c
dl_stop
dl_finish
