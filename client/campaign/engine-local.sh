#!/usr/bin/env bash
# engine-local.sh: the sequential execution engine of run-campaign.sh.
#
# usage: engine-local.sh JOBFILE [--jobs J] [--joblog FILE]
#
# JOBFILE holds one shell command line per job (the interface every engine takes; see
# engine-parallel.sh and docs/reproduction.md for a Slurm engine).  Runs them one after
# the other, in order, each with stdin from /dev/null; --jobs is accepted and ignored.
# --joblog appends "seq exit_status seconds command" per job.  Exits with the number of
# jobs that failed (at most 100), like GNU parallel.
set -uo pipefail
{ # all of the script is one compound command, read whole before it runs: editing the file
  # while it runs (a long campaign) cannot derail it
JOBFILE=${1:?usage: engine-local.sh JOBFILE [--jobs J] [--joblog FILE]}
shift
JOBLOG=
while [ $# -gt 0 ]; do
    case $1 in
    --jobs) shift 2 ;;
    --joblog) JOBLOG=$2; shift 2 ;;
    *) echo "engine-local.sh: unknown option $1" >&2; exit 255 ;;
    esac
done
failed=0
seq=0
interrupted=0
trap 'interrupted=1' INT TERM
while IFS= read -r line <&3; do
    [ -n "$line" ] || continue
    seq=$((seq + 1))
    t0=$(date +%s)
    bash -c "$line" < /dev/null
    rc=$?
    [ -z "$JOBLOG" ] || printf '%s\t%s\t%s\t%s\n' "$seq" "$rc" "$(($(date +%s) - t0))" "$line" >> "$JOBLOG"
    [ "$rc" = 0 ] || failed=$((failed + 1))
    [ $interrupted = 0 ] || break
done 3< "$JOBFILE"
[ $failed -le 100 ] || failed=100
exit $failed
}
