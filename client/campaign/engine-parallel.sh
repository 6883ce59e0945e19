#!/usr/bin/env bash
# engine-parallel.sh: the GNU parallel execution engine of run-campaign.sh.
#
# usage: engine-parallel.sh JOBFILE [--jobs J] [--joblog FILE]
#
# JOBFILE holds one shell command line per job (the interface every engine takes).  Runs
# them J at a time (default: the number of cores) with GNU parallel, in the file's order;
# each job's output is printed when it ends (one line per finished point), a progress bar
# goes to stderr when it is a terminal.  Ctrl-C: the running jobs are told to stop (each
# keeps its last checkpoint) and nothing new starts.  Exits with the number of jobs that
# failed (at most 100), as parallel does.
set -uo pipefail
JOBFILE=${1:?usage: engine-parallel.sh JOBFILE [--jobs J] [--joblog FILE]}
shift
JOBS=
JOBLOG=
while [ $# -gt 0 ]; do
    case $1 in
    --jobs) JOBS=$2; shift 2 ;;
    --joblog) JOBLOG=$2; shift 2 ;;
    *) echo "engine-parallel.sh: unknown option $1" >&2; exit 255 ;;
    esac
done
command -v parallel > /dev/null 2>&1 || {
    echo "engine-parallel.sh: GNU parallel is not installed (apt-get install parallel)" >&2
    exit 255
}
opts=(--will-cite --jobs "${JOBS:-$(nproc)}" --termseq 'TERM,30000,KILL,25')
[ -z "$JOBLOG" ] || opts+=(--joblog "$JOBLOG")
[ ! -t 2 ] || opts+=(--bar)
exec parallel "${opts[@]}" < "$JOBFILE"
