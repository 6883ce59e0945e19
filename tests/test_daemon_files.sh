# File commands end to end: record start/stop, save, load (good, bad, foreign), the data
# directory's name rules, export/import-lammps, a recording killed with the daemon.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_files "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }

dl_check "daemon starts" dl_start || dl_finish
dl_open a
dl_cmd a "set-n 300"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.001"
dl_cmd a "record start run1.h5 every=10 what=stress,energy,positions,contacts"
dl_check "record start: ok file=run1.h5 every=10" dl_prefix "$DL_REPLY" "ok file=run1.h5 every=10 what=stress,energy,positions,contacts"
dl_cmd a "record start run2.h5"
dl_check "second record start: err busy" dl_prefix "$DL_REPLY" "err busy "
dl_cmd a "run steps=500"
dl_cmd a "wait"
dl_check "run + wait" dl_prefix "$DL_REPLY" "ok finished=1"
dl_cmd a "status"
dl_note "$DL_REPLY"
dl_check "status while recording: record=run1.h5 record_samples=50" \
    dl_has "$DL_REPLY" " record=run1.h5 record_samples=50 "
dl_cmd a "record stop"
dl_check "record stop: 50 samples" dl_prefix "$DL_REPLY" "ok file=run1.h5 samples=50"
dl_cmd a "status"
dl_check "status after record stop: record=none" dl_has "$DL_REPLY" " record=none record_samples=0 "
dl_check "recording opens, 50 steps" test "$(h5dump -d /observables/strain/step -H "$DL_TMP/data/run1.h5" | grep -c '( 50 )')" -ge 1
h5dump -d /rheod/command_log "$DL_TMP/data/run1.h5" > "$DL_TMP/log.txt"
dl_check "command log in the recording" test -s "$DL_TMP/log.txt"
dl_cmd a "record stop"
dl_check "record stop twice: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "record start /etc/x.h5"
dl_check "absolute name: err forbidden" dl_prefix "$DL_REPLY" "err forbidden "
dl_cmd a "save ../x.h5"
dl_check "dot-dot: err forbidden" dl_prefix "$DL_REPLY" "err forbidden "
ln -s /etc/passwd "$DL_TMP/data/link.h5"
dl_cmd a "load link.h5"
dl_check "symlink: err forbidden" dl_prefix "$DL_REPLY" "err forbidden "

dl_cmd a "ramp-shear 0.001 0.005 strain=1"
dl_cmd a "pause"
dl_cmd a "save ck.h5"
dl_check "save: ok file=ck.h5" dl_prefix "$DL_REPLY" "ok file=ck.h5 step="
step_saved=$(kv step)
dl_cmd a "get-stress"
sxy_saved=$(kv sxy)
dl_cmd a "resume"
dl_cmd a "run steps=100"
dl_cmd a "wait" # the programme over before the failed loads (their "before" is its end)
dl_cmd a "status"
dl_note "after more steps: $DL_REPLY"

dl_cmd a "set-switch low=1 high=2"
dl_check "set-switch after the save" dl_prefix "$DL_REPLY" "ok on="
printf 'not a checkpoint\n' > "$DL_TMP/data/text.h5"
dl_cmd a "status"
before=$DL_REPLY
dl_cmd a "load text.h5"
dl_check "load text: err io" dl_prefix "$DL_REPLY" "err io "
dl_cmd a "load run1.h5"
dl_check "load a recording: err io (another format)" dl_prefix "$DL_REPLY" "err io "
dl_note "$DL_REPLY"
dl_cmd a "load missing.h5"
dl_check "load missing: err io" dl_prefix "$DL_REPLY" "err io "
dl_cmd a "status"
dl_check "the running sample is untouched by the failed loads" test "$(dl_kv "$before" step)" = "$(kv step)"
dl_cmd a "get-switches"
dl_check "the switch detector is untouched by the failed loads" dl_prefix "$DL_REPLY" "ok on=sxy low=1 high=2 "

dl_cmd a "load ck.h5"
dl_check "load ck.h5: ok, the ramp comes back paused" dl_prefix "$DL_REPLY" "ok file=ck.h5 state=paused n=300"
dl_check "load: the saved step" test "$(kv step)" = "$step_saved"
dl_cmd a "get-stress"
dl_check "load: the saved statistics" test "$(kv sxy)" = "$sxy_saved"
dl_cmd a "get-switches"
dl_check "load: the switch detector as saved (off)" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "resume"
dl_check "resume the loaded ramp" dl_prefix "$DL_REPLY" "ok"

dl_cmd a "stop"
dl_cmd a "prepare"
dl_cmd a "export-lammps conf.data"
dl_check "export-lammps (at zero offset)" dl_prefix "$DL_REPLY" "ok file=conf.data"
dl_cmd a "import-lammps conf.data"
dl_check "import-lammps" dl_prefix "$DL_REPLY" "ok file=conf.data n=300"
dl_cmd a "import-lammps nothere.data"
dl_check "import-lammps missing: the client's name in the message" dl_has "$DL_REPLY" " nothere.data"
dl_note "$DL_REPLY"

# a recording closed by shutdown
dl_cmd a "run forever"
dl_cmd a "record start shut.h5 every=5 what=all"
sleep 1
dl_check "shutdown: exit 0, sanitizer clean" dl_stop
dl_check "a recording closed by shutdown opens plainly" h5dump -H "$DL_TMP/data/shut.h5" >/dev/null 2>&1
dl_check "daemon starts again" dl_start || dl_finish
dl_open a
dl_cmd a "load ck.h5"
dl_check "load the checkpoint in a new daemon" dl_prefix "$DL_REPLY" "ok file=ck.h5 state=paused n=300"

# a recording killed with the daemon
dl_cmd a "run forever"
dl_cmd a "record start crash.h5 every=5 what=all"
sleep 3
kill -KILL "$DL_PID"; wait "$DL_PID" 2>/dev/null; DL_PID=
cp "$DL_TMP/data/crash.h5" "$DL_TMP/crash2.h5"
dl_check "killed recording: plain open refused (SWMR flag)" ! h5dump -H "$DL_TMP/data/crash.h5" >/dev/null 2>&1
dl_check "h5clear -s" h5clear -s "$DL_TMP/crash2.h5"
dl_check "then it opens" h5dump -H "$DL_TMP/crash2.h5" >/dev/null 2>&1
dl_note "$(h5dump -H -d /observables/strain/step "$DL_TMP/crash2.h5" | grep DATASPACE)"
dl_finish
