#!/usr/bin/env bash
# The Slurm engine of the campaign runner (client/campaign/engine-slurm.sh) against a real
# Slurm: a private one-node cluster (tests/slurm_lib.sh: slurm-wlm and munge from Debian,
# installed when missing; configuration, state, logs and ports of its own in a temporary
# directory), started here and stopped at the end, also on failure.
#
# Checks: a small campaign through --engine slurm (one array, a task per point, 2 CPUs per
# task from threads=) gives the numbers of --engine local bit for bit, with a joblog in
# parallel's format and an output file per task; its unstable point is reported failed
# with its reason and does not block the others; a task cancelled in mid-measurement
# (scancel) resumes from its checkpoint when the runner runs again, as does one whose batch
# shell alone gets SIGTERM (what --signal=B:TERM@60 sends before the time limit), one
# requeued (scontrol requeue) resumes within the same array, and all end with the numbers
# of an uninterrupted run; the same command after completion reruns nothing; --detach; Ctrl-C
# while the array is queued cancels it; an unknown engine, a missing sbatch, a campaign
# directory that cannot be written and a refused submission (no such partition) give a
# clear error, a non-zero exit and no run.log, joblog or job copies.
#
# usage: test_slurm.sh BINDIR      (ctest passes the build's bin/ directory)
# One line per check, then "test_slurm: N passed, M failed".  Exits 77 (skipped) when the
# cluster cannot be started here (not root, no packages, a daemon that does not start).
# 1-2 minutes with a Release build on two busy cores, about 4 under the sanitizers (plus
# the install, once).
set -u
{ # all of the script is one compound command, read whole before it runs

BIN=${1:?usage: test_slurm.sh BINDIR}
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
CAMP=$SRC/client/campaign
BIN=$(cd "$BIN" 2> /dev/null && pwd) || { echo "FAIL no directory $1"; exit 1; }
tmp=$(mktemp -d /tmp/slurm-test.XXXXXX)
export LC_ALL=C
. "$SRC/tests/slurm_lib.sh"
passed=0
failed=0
bg=
ro=

cleanup() {
    if [ -n "$bg" ]; then kill "$bg" 2> /dev/null; wait "$bg" 2> /dev/null; fi
    if [ -n "${SLURM_CONF:-}" ] && [ -n "$SLURM_DIR" ]; then
        # every job of this private cluster is ours: cancel them and let them stop
        squeue -h -o %A 2> /dev/null | sort -u | xargs -r scancel 2> /dev/null
        for _ in $(seq 60); do
            [ -z "$(squeue -h -o %A 2> /dev/null)" ] && break
            sleep 0.5
        done
    fi
    slurm_stop
    # a rheod of a killed job may still be about (only ours: their pid files are here)
    for f in "$tmp"/*/points/*/rheod.pid; do
        [ -f "$f" ] && kill "$(cat "$f")" 2> /dev/null
    done
    [ -z "$ro" ] || umount "$ro" 2> /dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

check() { # check DESCRIPTION COMMAND...: passes when COMMAND succeeds
    local what=$1
    shift
    if "$@"; then
        passed=$((passed + 1))
        echo "ok   $what [${SECONDS}s]"
    else
        failed=$((failed + 1))
        echo "FAIL $what [${SECONDS}s]"
        [ ! -s "$tmp/log" ] || sed 's/^/     log: /' "$tmp/log" | tail -n 12
        tail -n 6 "$SLURM_DIR/slurmctld.log" 2> /dev/null | sed 's/^/     slurmctld: /'
    fi
}
finish() {
    echo "test_slurm: $passed passed, $failed failed"
    [ "$failed" = 0 ]
    exit $?
}

if [ ! -x "$BIN/rheod" ] || [ ! -x "$BIN/rheoctl" ]; then
    echo "FAIL rheod and rheoctl must both be built in $BIN"
    failed=1
    finish
fi
if ! slurm_start "$tmp/slurm"; then
    echo "SKIP no Slurm here: $SLURM_WHY"
    exit 77
fi
echo "# a one-node Slurm: $(sinfo -h -o '%P %N %c CPUs %t') (SLURM_CONF=$SLURM_CONF)"

# runner ARGS...: run-campaign.sh with the build's binaries, output in $tmp/log, status $st
runner() {
    timeout 300 nice -n 10 "$CAMP/run-campaign.sh" --bin "$BIN" "$@" > "$tmp/log" 2>&1 < /dev/null
    st=$?
}
rows() { tail -n +2 "$1" | grep -c .; }
# cols FILE NAMES...: the named columns of a results table, one line per row
cols() {
    awk -F'\t' -v cs="${*:2}" 'NR == 1 { n = split(cs, c, " "); for (j = 1; j <= n; j++) for (i = 1; i <= NF; i++) if ($i == c[j]) k[j] = i; next }
        { s = ""; for (j = 1; j <= n; j++) s = s $k[j] " "; print s }' "$1"
}
NUMS=(id sigma sigma_err p p_err diss_drag z samples xi C_min bc)
# same_nums DIR_A DIR_B [POINT]: the NUMS of both results tables agree (and exist); with
# POINT, its streamed series too
same_nums() {
    local a b
    a=$(cols "$1/results.tsv" "${NUMS[@]}")
    b=$(cols "$2/results.tsv" "${NUMS[@]}")
    [ -n "$a" ] && [ "$a" = "$b" ] || return 1
    [ -z "${3:-}" ] || cmp -s "$1/points/$3/series.tsv" "$2/points/$3/series.tsv"
}
array_of() { awk 'END { print $1 }' "$1/slurm/arrays.txt" 2> /dev/null; }
# wait_ckpt POINTDIR: until the point has a checkpoint inside its measurement (60 s at most)
wait_ckpt() {
    for _ in $(seq 1200); do
        grep -qs 'phase=measure done=0\.[5-9]' "$1/ckpt.state" && return 0
        sleep 0.05
    done
    return 1
}

# ---- a small campaign, local and through Slurm
cat > "$tmp/small.txt" << 'EOF'
# three points of 100 disks with very short strains, two threads each; one unstable point
defaults n=100 skip=0.01 measure=0.02 ckpt=0.01 threads=2 observe=stress,energy,hist,corr,series
phi=0.79 rates=1e-2,2e-2
phi=0.80 rate=1e-2
phi=0.79 rate=1e-1 skip=0.2 measure=0.1 ckpt=0.1 dt=1   # dt=1: unstable within a few steps
EOF
BAD=phi0.79_rate1e-1_n100_seed1_dt1
runner "$tmp/small.txt" --engine local --out "$tmp/local"
check "local engine: 3 of the 4 points done (exit $st: the unstable one fails)" \
    test "$st" = 1 -a "$(rows "$tmp/local/results.tsv" 2> /dev/null)" = 3
runner "$tmp/small.txt" --engine slurm --jobs 2 --out "$tmp/s"
cp "$tmp/log" "$tmp/s.log"
ID=$(array_of "$tmp/s")
check "slurm engine: one array of 4 tasks, 2 CPUs each, 2 at a time" \
    bash -c "grep -q 'array $ID: 4 task(s), 2 CPU(s) each' '$tmp/log' &&
        [ \$(scontrol -o show job $ID | grep -c 'CPUs/Task=2 ') = 4 ] && scontrol -o show job $ID | grep -q 'ArrayTaskThrottle=2 '"
check "slurm engine: exit 1 (one point failed), 3 points done" \
    test "$st" = 1 -a "$(find "$tmp/s/points" -name "done" | wc -l)" = 3
check "slurm engine: the same numbers as the local engine, bit for bit" \
    same_nums "$tmp/s" "$tmp/local"
check "slurm engine: the same streamed series as the local engine" bash -c "
    for d in '$tmp/local'/points/*/series.tsv; do p=\${d#'$tmp/local/'}; cmp -s \$d '$tmp/s/'\$p || exit 1; done"
check "the unstable point: failed, with rheod's reason, listed by the runner" \
    bash -c "grep -q 'unstable' '$tmp/s/points/$BAD/failed' && grep -q '^run-campaign.sh: failed: $BAD: ' '$tmp/log'"
check "joblog.txt: parallel's header, 4 rows, the failed point with exit 1" \
    bash -c "head -n 1 '$tmp/s/joblog.txt' | grep -q '^Seq	Host	Starttime	JobRuntime	Send	Receive	Exitval	Signal	Command$' &&
        [ \$(tail -n +2 '$tmp/s/joblog.txt' | grep -c .) = 4 ] &&
        [ \$(awk -F'\t' 'NR > 1 && \$7 == 0' '$tmp/s/joblog.txt' | wc -l) = 3 ] &&
        awk -F'\t' 'NR > 1 && \$7 == 1' '$tmp/s/joblog.txt' | grep -q '/$BAD'"
check "an output file per task in the campaign directory" \
    bash -c "[ \$(ls '$tmp/s/slurm/${ID}'_[1-4].out | wc -l) = 4 ] && grep -q '^done phi0.80' '$tmp/s/slurm/${ID}'_*.out"
check "run.log: one line, engine=slurm" bash -c "[ \$(wc -l < '$tmp/s/run.log') = 1 ] && grep -q 'engine=slurm jobs=2 ran=4 .* done=3/4' '$tmp/s/run.log'"

# ---- a rate ladder (run-chain.sh: one job line for the rungs of one sample) is one task
if [ -f "$CAMP/run-chain.sh" ]; then
    cat > "$tmp/ladder.txt" << 'EOF'
defaults n=100 ckpt=0.02 observe=stress,energy,hist ladder=down
phi=0.79 rate=2e-2 skip=0.02 measure=0.04
phi=0.79 rates=1e-2,5e-3 skip=0.01 measure=0.04
phi=0.80 rate=2e-2 skip=0.02 measure=0.04
EOF
    runner "$tmp/ladder.txt" --engine local --out "$tmp/lad-local"
    check "ladder, local engine: 4 points done (exit $st)" test "$st" = 0
    runner "$tmp/ladder.txt" --engine slurm --out "$tmp/lad"
    check "ladder, slurm engine: one array of 2 tasks (a ladder of 3 rungs, a point), exit $st" \
        bash -c "[ $st = 0 ] && grep -q 'array [0-9]*: 2 task(s)' '$tmp/log' && [ \$(find '$tmp/lad/points' -name done | wc -l) = 4 ]"
    check "ladder, slurm engine: the numbers of the local engine, bit for bit" same_nums "$tmp/lad" "$tmp/lad-local"
else
    echo "skip no run-chain.sh here: no rate ladder to run through Slurm"
fi

# ---- a point cancelled in mid-measurement (scancel) resumes when the runner runs again
cat > "$tmp/long.txt" << 'EOF'
phi=0.79 rate=1e-3 n=400 skip=0.05 measure=3 ckpt=0.5 observe=stress,energy,hist,corr,series
EOF
PID=phi0.79_rate1e-3_n400_seed1
runner "$tmp/long.txt" --engine local --out "$tmp/ref"
check "uninterrupted reference point (local engine, exit $st)" test "$st" = 0
P=$tmp/cancel/points/$PID
nice -n 10 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/long.txt" --engine slurm --out "$tmp/cancel" \
    > "$tmp/cancel.log" 2>&1 < /dev/null &
bg=$!
ok=0
wait_ckpt "$P" && scancel "$(array_of "$tmp/cancel")" && ok=1
wait "$bg"
st=$?
bg=
cp "$tmp/cancel.log" "$tmp/log"
check "scancel after a checkpoint of the measurement: the runner fails (exit $st), no done marker" \
    test "$ok" = 1 -a "$st" = 1 -a ! -f "$P/done"
check "scancel: the task is reported cancelled, the point's failed says so, its checkpoint stays" \
    bash -c "grep -q 'task .*_1 .*cancelled' '$tmp/log' && grep -q 'cancelled' '$P/failed' && ls '$P'/ck-measure-*.h5 > /dev/null"
check "scancel: the task stopped its rheod (no daemon left)" \
    bash -c "! kill -0 \$(cat '$P/rheod.pid') 2> /dev/null"
runner "$tmp/long.txt" --engine slurm --out "$tmp/cancel"
check "scancel: the same command again finishes the point (exit $st)" test "$st" = 0 -a -f "$P/done"
check "scancel: resumed with load of its checkpoint, one new sample in all" \
    bash -c "grep -q 'resumed from ck-measure-' '$P/job.log' && [ \$(grep -c 'new sample' '$P/job.log') = 1 ] && [ ! -f '$P/failed' ]"
check "scancel: the numbers and the series of the uninterrupted run, bit for bit" \
    same_nums "$tmp/cancel" "$tmp/ref" "$PID"

# resumed_same DIR: exit 0, the point resumed from a checkpoint of its measurement, and its
# numbers and series are those of the uninterrupted reference
resumed_same() {
    [ "$st" = 0 ] && grep -q 'resumed from ck-measure-' "$1/points/$PID/job.log" &&
        same_nums "$1" "$tmp/ref" "$PID"
}

# ---- SIGTERM to the batch shell only, as Slurm's warning before the time limit
# (--signal=B:TERM@60) sends it: the task stops its job's whole process group
P=$tmp/term/points/$PID
nice -n 10 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/long.txt" --engine slurm --out "$tmp/term" \
    > "$tmp/term.log" 2>&1 < /dev/null &
bg=$!
ok=0
wait_ckpt "$P" && scancel --batch --signal=TERM "$(array_of "$tmp/term")_1" && ok=1
wait "$bg"
st=$?
bg=
cp "$tmp/term.log" "$tmp/log"
check "SIGTERM to the batch shell in mid-measurement: the runner fails (exit $st), no done marker" \
    test "$ok" = 1 -a "$st" = 1 -a ! -f "$P/done"
check "SIGTERM: reported as Slurm's SIGTERM, rheod stopped, the checkpoint stays" \
    bash -c "grep -q \"stopped by Slurm's SIGTERM\" '$P/failed' && grep -q terminated '$P/job.log' &&
        ! kill -0 \$(cat '$P/rheod.pid') 2> /dev/null && ls '$P'/ck-measure-*.h5 > /dev/null"
runner "$tmp/long.txt" --engine slurm --out "$tmp/term"
check "SIGTERM: the same command again resumes and ends with the uninterrupted numbers (exit $st)" \
    resumed_same "$tmp/term"

# ---- a point requeued in mid-measurement (scontrol requeue) resumes within the array
P=$tmp/requeue/points/$PID
nice -n 10 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/long.txt" --engine slurm --out "$tmp/requeue" \
    > "$tmp/requeue.log" 2>&1 < /dev/null &
bg=$!
ok=0
if wait_ckpt "$P"; then
    A=$(array_of "$tmp/requeue")
    # Slurm holds a requeued job back for two minutes (BeginTime): once it is pending
    # again (the requeue is done when the job has stopped), let it start two seconds
    # later - slurmd refuses a launch whose credential dates from the second in which it
    # killed the job ("already killed, do not launch batch job")
    scontrol requeue "${A}_1" && ok=1
    for _ in $(seq 300); do
        scontrol -o show job "${A}_1" 2> /dev/null | grep -q 'JobState=PENDING .*Restarts=[1-9]' && break
        sleep 0.1
    done
    sleep 2
    scontrol update jobid="${A}_1" StartTime=now
fi
wait "$bg"
st=$?
bg=
cp "$tmp/requeue.log" "$tmp/log"
check "scontrol requeue after a checkpoint of the measurement: the runner waits and succeeds (exit $st)" \
    test "$ok" = 1 -a "$st" = 0 -a -f "$P/done"
check "requeue: the task ran twice (restart 1), the second resumed from its checkpoint" \
    bash -c "grep -q 'restart 1' '$tmp/requeue/slurm/${A}_1.out' && grep -q 'resumed from ck-measure-' '$P/job.log' &&
        [ \$(grep -c 'new sample' '$P/job.log') = 1 ]"
check "requeue: the numbers and the series of the uninterrupted run, bit for bit" \
    same_nums "$tmp/requeue" "$tmp/ref" "$PID"

# ---- the same command after completion reruns nothing
before=$(stat -c %Y "$P/done")
runner "$tmp/long.txt" --engine slurm --out "$tmp/requeue"
check "rerun after completion: exit 0, nothing to run, no new array, done untouched" \
    bash -c "[ $st = 0 ] && grep -q '1 done, 0 to run' '$tmp/log' && [ \$(wc -l < '$tmp/requeue/slurm/arrays.txt') = 1 ] &&
        [ $before = \$(stat -c %Y '$P/done') ]"

# ---- --detach: the array id and how to collect; a rerun while it is queued is refused
cat > "$tmp/tiny.txt" << 'EOF'
defaults n=100 skip=0.01 measure=0.02 ckpt=0.01
phi=0.79 rates=1e-2,2e-2
EOF
runner "$tmp/tiny.txt" --engine slurm --detach --sbatch-args "--begin=now+1hour" --out "$tmp/det"
A=$(array_of "$tmp/det")
check "--detach: exit $st at once, the array id and how to collect" \
    bash -c "[ $st = 0 ] && grep -q 'array $A: 2 task' '$tmp/log' && grep -q 'detached: .*squeue -j $A.*collect.sh' '$tmp/log' &&
        [ \$(squeue -h -r -j $A -t PD | wc -l) = 2 ] && [ ! -f '$tmp/det/run.log' ]"
runner "$tmp/tiny.txt" --engine slurm --out "$tmp/det"
check "a rerun while the detached array is queued is refused (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'array $A of .* is still queued or running' '$tmp/log' && [ \$(wc -l < '$tmp/det/slurm/arrays.txt') = 1 ]"
scontrol update jobid="$A" StartTime=now > /dev/null 2>&1
for _ in $(seq 240); do [ -z "$(squeue -h -j "$A" 2> /dev/null)" ] && break; sleep 0.25; done
runner "$tmp/tiny.txt" --engine slurm --out "$tmp/det"
check "after the detached array: the same command collects (exit $st, 2 rows), reruns nothing" \
    bash -c "[ $st = 0 ] && grep -q '2 done, 0 to run' '$tmp/log' && [ \$(tail -n +2 '$tmp/det/results.tsv' | grep -c .) = 2 ]"

# ---- Ctrl-C while the array is queued cancels it
# with job control the runner gets a process group of its own and SIGINT is not ignored
# in it (a script's background commands ignore SIGINT otherwise)
set -m
nice -n 10 "$CAMP/run-campaign.sh" --bin "$BIN" "$tmp/tiny.txt" --engine slurm \
    --sbatch-args "--begin=now+1hour" --out "$tmp/int" > "$tmp/int.log" 2>&1 < /dev/null &
bg=$!
set +m
for _ in $(seq 200); do [ -n "$(array_of "$tmp/int")" ] && break; sleep 0.1; done
A=$(array_of "$tmp/int")
queued=$(squeue -h -r -j "$A" -t PD 2> /dev/null | wc -l)
kill -INT -- -"$bg" 2> /dev/null # the terminal's Ctrl-C: SIGINT to the runner's process group
wait "$bg"
st=$?
bg=
cp "$tmp/int.log" "$tmp/log"
check "Ctrl-C while queued: the array is cancelled (scancel), the runner exits $st" \
    bash -c "[ '$queued' = 2 ] && [ $st != 0 ] && grep -q 'interrupted: cancelling array $A' '$tmp/log' &&
        [ -z \"\$(squeue -h -j $A)\" ] && scontrol -o show job $A | grep -q 'JobState=CANCELLED'"

# ---- bad input and faults: a clear error, a non-zero exit, no half-written state
nothing_left() { # nothing_left DIR: no run.log, no joblog, no job copy or array record
    [ ! -e "$1/run.log" ] && [ ! -e "$1/joblog.txt" ] && ! ls "$1"/slurm/jobs-* > /dev/null 2>&1 &&
        [ ! -e "$1/slurm/arrays.txt" ]
}
runner "$tmp/tiny.txt" --engine pbs --out "$tmp/pbs"
check "an unknown engine is refused before anything is made (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q -- '--engine: parallel, local or slurm, not pbs' '$tmp/log' && [ ! -e '$tmp/pbs' ]"
mkdir -p "$tmp/nosbatch"
for d in /usr/local/bin /usr/bin /bin /usr/sbin /sbin; do
    for f in "$d"/*; do
        case ${f##*/} in sbatch | squeue | scancel | scontrol | sinfo | sacct | srun) continue ;; esac
        [ -e "$tmp/nosbatch/${f##*/}" ] || ln -s "$f" "$tmp/nosbatch/${f##*/}"
    done
done
PATH=$tmp/nosbatch runner "$tmp/tiny.txt" --engine slurm --out "$tmp/nosb"
check "no sbatch on PATH: a clear error (exit $st), nothing submitted, nothing half-written" \
    bash -c "[ $st != 0 ] && grep -q 'sbatch is not on PATH' '$tmp/log' && grep -q 'nothing was submitted' '$tmp/log' &&
        $(declare -f nothing_left); nothing_left '$tmp/nosb'"
runner "$tmp/tiny.txt" --engine slurm --sbatch-args "--partition=nosuch" --out "$tmp/part"
check "a refused submission (no such partition): sbatch's reason, exit $st, nothing half-written" \
    bash -c "[ $st != 0 ] && grep -q 'sbatch refused the array: .*[Ii]nvalid partition' '$tmp/log' &&
        $(declare -f nothing_left); nothing_left '$tmp/part' && [ ! -e '$tmp/part/results.tsv' ]"
printf 'not a directory\n' > "$tmp/afile"
runner "$tmp/tiny.txt" --engine slurm --out "$tmp/afile/out"
check "a campaign directory that cannot be made: a clear error (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'cannot write the campaign directory' '$tmp/log'"
mkdir -p "$tmp/ro"
if mount -t tmpfs -o ro,size=1m tmpfs "$tmp/ro" 2> /dev/null; then
    ro=$tmp/ro
    runner "$tmp/tiny.txt" --engine slurm --out "$tmp/ro/camp"
    check "a read-only campaign directory: a clear error (exit $st)" \
        bash -c "[ $st != 0 ] && grep -q 'cannot write the campaign directory' '$tmp/log'"
    umount "$tmp/ro" && ro=
else
    echo "skip no read-only mount here (mount -t tmpfs -o ro): only the not-a-directory case"
fi
finish
}
