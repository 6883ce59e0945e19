#!/usr/bin/env bash
# engine-slurm.sh: the Slurm execution engine of run-campaign.sh.
#
# usage: engine-slurm.sh JOBFILE [--jobs J] [--joblog FILE]
#
# JOBFILE holds one shell command line per job (the interface every engine takes).  They
# become ONE job array, one task per line, submitted from the directory of JOBFILE (the
# campaign directory, DIR):
#   sbatch --wait --array=1-N[%J] --cpus-per-task=T --requeue --signal=B:TERM@60
#          --time=M --output=DIR/slurm/%A_%a.out --open-mode=append
#          [$RHEOD_SBATCH_ARGS] DIR/slurm/task.sh DIR/slurm/jobs-TAG.txt
# T is the largest threads= of the points the lines run (their point.txt; 1 by default).
# M (minutes) is twice the estimated time of the longest line (its points' particle-steps
# at 4.5e7 per CPU-second and T CPUs) plus 10 minutes, at most the partition's time limit;
# it only has to cover a checkpoint interval: a task stopped by its limit, preempted or
# requeued continues from its last checkpoint when it runs again.  The lines are copied to
# DIR/slurm/jobs-TAG.txt, so rewriting JOBFILE cannot change what a queued task runs.
# task.sh runs its line in a process group of its own, with TMPDIR the node's (when it is
# unset, missing or too long for a socket path: /tmp); on SIGTERM (Slurm's warning 60 s
# before the time limit, scancel, a requeue) the whole group gets SIGTERM: run-point.sh
# stops its rheod and keeps the last checkpoint.  Each task leaves DIR/slurm/%A_%a.out
# (its output, appended over restarts) and DIR/slurm/exit-%A_%a (host, start, seconds,
# exit status of its line, restart count, 1 when a signal stopped it).
#
# RHEOD_SBATCH_ARGS: site options, words separated by spaces, given after the engine's own
# (so --time=... there replaces the estimate), e.g. "--partition=short --account=proj".
# RHEOD_SLURM_DETACH=1: submit without --wait, print the array id and how to collect, exit.
#
# --jobs J throttles the array to J tasks at a time (default: as many as Slurm gives).
# --joblog FILE appends one row per task in GNU parallel's format (Seq Host Starttime
# JobRuntime Send Receive Exitval Signal Command; the header when FILE is new).  The state
# of each task comes from sacct when Slurm keeps accounting, else from scontrol (the
# controller remembers a finished job for MinJobAge), else from the job completion log
# (JobCompType=jobcomp/filetxt); the exit status, host and times from the task's own
# exit record.  A task that did not complete is reported on stderr with its state, and
# its unfinished points get DIR/points/ID/failed with that reason unless the job wrote one.
#
# Before submitting: sbatch, squeue, scancel and scontrol must be on PATH; DIR writable;
# no earlier array of this DIR still queued or running (DIR/slurm/arrays.txt); the
# binaries the lines name must exist here (the nodes need them at the same paths); a
# warning when DIR is on a node-local file system (tmpfs, /tmp) and the partition has
# other nodes than this host.  Ctrl-C (SIGINT, SIGTERM, SIGHUP) while the array is queued
# or running cancels it (scancel) and waits for its tasks to stop.
# Exit status: the number of tasks that did not complete (at most 100), as parallel's;
# 255 when nothing was submitted (an error above, or sbatch refused the array).
set -uo pipefail
{ # all of the script is one compound command, read whole before it runs
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
refuse() { # nothing submitted
    say "$*"
    exit 255
}

JOBFILE=${1:-}
[[ -n $JOBFILE && -f $JOBFILE ]] || refuse "usage: engine-slurm.sh JOBFILE [--jobs J] [--joblog FILE]"
shift
JOBS=
JOBLOG=
while [ $# -gt 0 ]; do
    case $1 in
    --jobs) JOBS=${2:-}; shift 2 || shift ;;
    --joblog) JOBLOG=${2:-}; shift 2 || shift ;;
    *) refuse "unknown option $1" ;;
    esac
done
[ -z "$JOBS" ] || [[ $JOBS =~ ^[1-9][0-9]*$ ]] || refuse "--jobs: a positive number, not $JOBS"
for c in sbatch squeue scancel scontrol; do
    command -v "$c" > /dev/null 2>&1 ||
        refuse "$c is not on PATH: the Slurm engine needs Slurm's client commands on this host (sbatch, squeue, scancel, scontrol)"
done
DIR=$(cd "$(dirname "$JOBFILE")" && pwd)
SD=$DIR/slurm
{ mkdir -p "$SD" 2> /dev/null && [ -w "$SD" ]; } || refuse "cannot write $SD (the campaign directory must be writable)"
read -ra SITE <<< "${RHEOD_SBATCH_ARGS:-}"

# ---- an earlier array of this directory that is still about would run the same points
if [ -f "$SD/arrays.txt" ]; then
    while read -r old _; do
        [[ $old =~ ^[0-9]+$ ]] || continue
        if [ -n "$(squeue -h -j "$old" -o %i 2> /dev/null | head -n 1)" ]; then
            refuse "array $old of $DIR is still queued or running: wait for it (squeue -j $old) or cancel it (scancel $old)"
        fi
    done < "$SD/arrays.txt"
fi

# ---- the lines: their points (for threads=, the cost and the failed markers), binaries
mapfile -t LINES < <(grep . "$JOBFILE")
N=${#LINES[@]}
[ "$N" -gt 0 ] || exit 0
declare -a PTS # the point directories of line k, space-separated
THREADS=1
LONGEST=0
for k in "${!LINES[@]}"; do
    # the words of the line as the shell reads them (printf %q quoting); a line with more
    # than one command (a && b) is split at blanks
    eval "words=(${LINES[$k]})" 2> /dev/null || read -ra words <<< "${LINES[$k]}"
    pts=
    cost=0
    prev=
    # shellcheck disable=SC2154 # words: set by the eval
    for w in "${words[@]}"; do
        if [ -f "$w/point.txt" ]; then
            pts+="$w "
            spec=$(grep -v '^#' "$w/point.txt" | head -n 1)
            t=$(spec_get threads "$spec")
            [ -z "$t" ] || [ "$t" -le "$THREADS" ] || THREADS=$t
            cost=$(awk -v a="$cost" -v b="$(point_cost "$spec")" 'BEGIN { print a + b }')
        elif [[ $w == /* && ( $prev == --rheod || $prev == --rheoctl || $w == *.sh ) ]]; then
            [ -x "$w" ] || [ -f "$w" ] || refuse "line $((k + 1)) names $w, which is not here (the nodes need it at the same path)"
        fi
        prev=$w
    done
    PTS[k]=$pts
    LONGEST=$(awk -v a="$LONGEST" -v b="$cost" 'BEGIN { print (b > a) ? b : a }')
done

# ---- the partition (the site's --partition, else the default) and its time limit
PART=
prev=
for w in "${SITE[@]}"; do
    case $w in --partition=*) PART=${w#*=} ;; -p*) [ "$w" = -p ] || PART=${w#-p} ;; esac
    [ "$prev" != -p ] && [ "$prev" != --partition ] || PART=$w
    prev=$w
done
PINFO=$(sinfo -h -o '%P %l %N' 2> /dev/null || true)
if [ -z "$PART" ]; then
    PART=$(awk '$1 ~ /\*$/ { sub(/\*$/, "", $1); print $1; exit }' <<< "$PINFO")
fi
# minutes of a Slurm time (infinite, [D-]HH:MM:SS, MM:SS, MM)
PMAX=$(awk -v p="$PART" '{ q = $1; sub(/\*$/, "", q) } q == p { t = $2
    if (t == "infinite" || t == "UNLIMITED") { print ""; exit }
    d = 0; if (index(t, "-")) { d = substr(t, 1, index(t, "-") - 1); t = substr(t, index(t, "-") + 1) }
    n = split(t, a, ":")
    m = (n == 3) ? a[1] * 60 + a[2] + a[3] / 60 : (n == 2) ? a[1] + a[2] / 60 : a[1]
    printf "%d\n", d * 1440 + m; exit }' <<< "$PINFO")
TIME=$(awk -v c="$LONGEST" -v t="$THREADS" -v max="$PMAX" 'BEGIN {
    m = int(2 * c / 4.5e7 / t / 60 + 10.999); if (max != "" && m > max) m = max; print m }')

# ---- what the nodes need: DIR on a file system they share
fs=$(stat -f -c %T "$DIR" 2> /dev/null || echo unknown)
nodes=$(awk -v p="$PART" '{ q = $1; sub(/\*$/, "", q) } q == p { print $3; exit }' <<< "$PINFO")
here=$(hostname -s)
if [ -n "$nodes" ] && [ "$nodes" != "$here" ]; then
    case $fs:$DIR in
    tmpfs:* | ramfs:* | overlayfs:* | *:/tmp/* | *:/var/tmp/* | *:/dev/shm/*)
        say "warning: $DIR is on a node-local file system ($fs) and partition $PART has the nodes $nodes: the campaign directory must be on a file system the nodes share" ;;
    esac
fi

# ---- the task script and the frozen copy of the lines
TAG=$(date +%Y%m%dT%H%M%S)-$$
COPY=$SD/jobs-$TAG.txt
{ printf '%s\n' "${LINES[@]}" > "$COPY.tmp" && mv -f "$COPY.tmp" "$COPY"; } || refuse "cannot write $COPY"
cat > "$SD/task.sh.tmp" << 'EOF'
#!/bin/bash
# One task of a rheod campaign array (written by engine-slurm.sh): runs line
# $SLURM_ARRAY_TASK_ID of the job file $1 and records how it ended in exit-JOB_TASK.
set -u
jobs=$1
host=$(hostname -s)
tag=${SLURM_ARRAY_JOB_ID}_$SLURM_ARRAY_TASK_ID
if [ ! -r "$jobs" ]; then
    echo "task $tag on $host: cannot read $jobs: the campaign directory must be on a file system the nodes share" >&2
    exit 3
fi
line=$(sed -n "${SLURM_ARRAY_TASK_ID}p" "$jobs")
# the socket of the job goes to the node's temporary directory (a socket path has < 108 bytes)
if [ -z "${TMPDIR:-}" ] || [ ! -d "$TMPDIR" ] || [ ! -w "$TMPDIR" ] || [ ${#TMPDIR} -gt 80 ]; then
    TMPDIR=/tmp
fi
export TMPDIR
t0=$(date +%s.%N)
echo "$(date '+%FT%T') task $tag (job $SLURM_JOB_ID, restart ${SLURM_RESTART_COUNT:-0}) on $host, TMPDIR=$TMPDIR: $line"
set -m # the job in a process group of its own, so that a signal reaches its rheod too
bash -c "$line" < /dev/null &
child=$!
set +m
term=0
trap 'term=1; echo "$(date "+%FT%T") task $tag: signalled, stopping the job (its checkpoint stays)"; kill -TERM -- -$child 2> /dev/null' TERM INT USR1
rc=0
while :; do
    wait "$child"
    rc=$?
    kill -0 "$child" 2> /dev/null || break
done
wait "$child" 2> /dev/null
r=$?
[ $r = 127 ] || rc=$r
t1=$(date +%s.%N)
rec=${jobs%/*}/exit-$tag
printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$host" "$t0" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')" \
    "$rc" "${SLURM_RESTART_COUNT:-0}" "$term" > "$rec.tmp" && mv -f "$rec.tmp" "$rec"
echo "$(date '+%FT%T') task $tag: exit $rc"
exit "$rc"
EOF
mv -f "$SD/task.sh.tmp" "$SD/task.sh" || refuse "cannot write $SD/task.sh"

# ---- submit
opts=(--parsable --job-name="rheod-${DIR##*/}" --array="1-$N${JOBS:+%$JOBS}" --ntasks=1
    --cpus-per-task="$THREADS" --requeue --signal=B:TERM@60 --time="$TIME"
    --output="$SD/%A_%a.out" --open-mode=append --chdir="$DIR" --export=ALL)
DETACH=${RHEOD_SLURM_DETACH:-0}
[ "$DETACH" = 1 ] || opts=(--wait "${opts[@]}")
interrupted=0
trap 'interrupted=1' INT TERM HUP
sbatch "${opts[@]}" "${SITE[@]}" "$SD/task.sh" "$COPY" > "$SD/sbatch-$TAG.out" 2> "$SD/sbatch-$TAG.err" < /dev/null &
SBPID=$!
ID=
while :; do
    ID=$(grep -m 1 -oE '^[0-9]+' "$SD/sbatch-$TAG.out" 2> /dev/null)
    [ -z "$ID" ] || break
    kill -0 "$SBPID" 2> /dev/null || break
    sleep 0.2
done
[ -n "$ID" ] || ID=$(grep -m 1 -oE '^[0-9]+' "$SD/sbatch-$TAG.out" 2> /dev/null)
if [ -z "$ID" ]; then
    wait "$SBPID"
    why=$(grep -v '^$' "$SD/sbatch-$TAG.err" | tail -n 3 | tr '\n' ' ')
    rm -f "$COPY" "$SD/sbatch-$TAG.out" "$SD/sbatch-$TAG.err"
    refuse "sbatch refused the array: ${why:-no job id and no message}"
fi
printf '%s %s %s\n' "$ID" "$TAG" "$N" >> "$SD/arrays.txt"
say "array $ID: $N task(s), ${THREADS} CPU(s) each, --time=$TIME min${PART:+, partition $PART}${JOBS:+, $JOBS at a time}; output in $SD/${ID}_*.out"
if [ "$DETACH" = 1 ]; then
    wait "$SBPID" 2> /dev/null
    say "detached: follow it with 'squeue -j $ID', stop it with 'scancel $ID'; when it is done, run the same run-campaign.sh command again (it reruns nothing finished and collects), or collect.sh $DIR"
    exit 0
fi
while kill -0 "$SBPID" 2> /dev/null && [ $interrupted = 0 ]; do
    wait "$SBPID" 2> /dev/null
done
if [ $interrupted = 1 ]; then
    say "interrupted: cancelling array $ID (scancel); its tasks keep their last checkpoints"
    scancel "$ID" 2> /dev/null
fi
# sbatch --wait can return while a cancelled task is still completing: its state is final
# (and its job has stopped) once squeue no longer lists it; tasks stop within KillWait
for _ in $(seq 600); do
    [ -n "$(squeue -h -j "$ID" -o %i 2> /dev/null | head -n 1)" ] || break
    sleep 0.5
done
[ $interrupted = 0 ] || kill "$SBPID" 2> /dev/null
wait "$SBPID" 2> /dev/null

# ---- the end of each task: STATE EXIT(a:b) NODE REASON per task id into $states
states=$(mktemp)
trap 'rm -f "$states"' EXIT
src=
if out=$(sacct -n -P -X -j "$ID" --format=JobID,State,ExitCode,NodeList,Reason 2> /dev/null) && [ -n "$out" ]; then
    src=sacct
    awk -F'|' -v id="$ID" 'index($1, id "_") == 1 { t = substr($1, length(id) + 2)
        if (t ~ /^[0-9]+$/) { split($2, s, " "); print t "\t" s[1] "\t" $3 "\t" $4 "\t" $5 } }' <<< "$out" > "$states"
fi
if [ ! -s "$states" ] && out=$(scontrol -o show job "$ID" 2> /dev/null) && [ -n "$out" ]; then
    src=scontrol
    awk '{ delete v; for (i = 1; i <= NF; i++) { e = index($i, "="); if (e) v[substr($i, 1, e - 1)] = substr($i, e + 1) }
        if (v["ArrayTaskId"] ~ /^[0-9]+$/) print v["ArrayTaskId"] "\t" v["JobState"] "\t" v["ExitCode"] "\t" v["NodeList"] "\t" v["Reason"] }' \
        <<< "$out" > "$states"
fi
if [ ! -s "$states" ]; then
    jc=$(scontrol show config 2> /dev/null | awk -F' = ' '$1 ~ /^JobCompType/ { t = $2 } $1 ~ /^JobCompLoc/ { l = $2 }
        END { if (t == "jobcomp/filetxt") print l }')
    if [ -n "$jc" ] && [ -r "$jc" ]; then
        src=jobcomp
        awk -v id="$ID" '{ delete v; for (i = 1; i <= NF; i++) { e = index($i, "="); if (e) v[substr($i, 1, e - 1)] = substr($i, e + 1) }
            if (v["ArrayJobId"] == id) s[v["ArrayTaskId"]] = v["ArrayTaskId"] "\t" v["JobState"] "\t" v["ExitCode"] "\t" v["NodeList"] "\t-" }
            END { for (t in s) print s[t] }' "$jc" > "$states"
    fi
fi
[ -n "$src" ] || say "no state of array $ID from Slurm (sacct, scontrol, jobcomp/filetxt): the tasks' own exit records decide"

# ---- joblog rows, and the tasks that did not complete
if [ -n "$JOBLOG" ] && [ ! -s "$JOBLOG" ]; then
    printf 'Seq\tHost\tStarttime\tJobRuntime\tSend\tReceive\tExitval\tSignal\tCommand\n' > "$JOBLOG"
fi
failed=0
for k in $(seq "$N"); do
    line=${LINES[$((k - 1))]}
    IFS=$'\t' read -r st ex node reason < <(awk -F'\t' -v k="$k" '$1 == k { print $2 "\t" $3 "\t" $4 "\t" $5; exit }' "$states")
    host=$node start=0 secs=0 rc='' term=0
    if [ -f "$SD/exit-${ID}_$k" ]; then
        IFS=$'\t' read -r host start secs rc _ term < "$SD/exit-${ID}_$k"
    fi
    sig=${ex#*:}
    [[ $sig =~ ^[0-9]+$ ]] || sig=0
    [ -n "$rc" ] || rc=${ex%%:*}
    [[ $rc =~ ^[0-9]+$ ]] || rc=-1
    [ -z "$JOBLOG" ] || printf '%s\t%s\t%s\t%s\t0\t0\t%s\t%s\t%s\n' "$k" "${host:-?}" "$start" "$secs" "$rc" "$sig" "$line" >> "$JOBLOG"
    if [ "${st:-}" = COMPLETED ] || { [ -z "${st:-}" ] && [ "$rc" = 0 ]; }; then
        continue
    fi
    failed=$((failed + 1))
    case ${st:-unknown} in
    CANCELLED) why="cancelled (scancel or the runner's Ctrl-C)" ;;
    TIMEOUT) why="stopped at its time limit (--time=$TIME min)" ;;
    PREEMPTED) why="preempted" ;;
    NODE_FAIL | BOOT_FAIL) why="its node failed ($st)" ;;
    OUT_OF_MEMORY) why="out of memory" ;;
    FAILED)
        why="exit $rc"
        [ "$term" != 1 ] || why="stopped by Slurm's SIGTERM (the warning 60 s before its time limit of $TIME min, or a preemption)"
        ;;
    unknown) why="no state from Slurm, exit ${rc/#-1/unknown}" ;;
    *) why="ended $st" ;;
    esac
    [ -f "$SD/exit-${ID}_$k" ] || [ "${st:-}" = CANCELLED ] ||
        why+="; no exit record from the task: are $DIR and the binaries on a file system node ${node:-?} shares?"
    say "task ${ID}_$k ${host:+on $host }${why}${reason:+ (Slurm: $reason)}: $line"
    for pd in ${PTS[$((k - 1))]}; do
        # a reason run-point.sh wrote during this array is the better one
        if [ ! -f "$pd/done" ] && { [ ! -f "$pd/failed" ] || [ "$pd/failed" -ot "$COPY" ]; }; then
            printf 'Slurm task %s_%s: %s (its last checkpoint stays: run again to continue)\n' "$ID" "$k" "$why" > "$pd/failed.tmp" &&
                mv -f "$pd/failed.tmp" "$pd/failed"
        fi
    done
done
[ -z "$src" ] || [ "$src" = sacct ] || [ "$failed" = 0 ] || say "(task states from $src: this Slurm keeps no accounting for sacct)"
[ -s "$SD/sbatch-$TAG.err" ] || rm -f "$SD/sbatch-$TAG.err" "$SD/sbatch-$TAG.out"
[ $interrupted = 0 ] || exit 130
[ $failed -le 100 ] || failed=100
exit $failed
}
