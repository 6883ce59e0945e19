#!/usr/bin/env bash
# run-chain.sh: the rungs of a ladder as one job: run-point.sh on each point directory in
# turn, each rung continuing from the state the one before it ended in (run-point.sh reads
# the previous rung's final.h5; the order is the campaign's, run-campaign.sh gives it).
#
# usage: run-chain.sh [--rheod PATH] [--rheoctl PATH] [--total K] POINTDIR...
#
# Rungs already done are passed over (run-point.sh says "done ID (already)"); the first
# rung that fails ends the job with status 1, and the rungs after it are left as they are
# (not run, not failed: they run when the campaign is run again).  TERM and INT are passed
# to the rung running, which keeps its last checkpoint, and end the job.
set -uo pipefail
{ # all of the script is one compound command, read whole before it runs
opts=()
while [ $# -gt 0 ]; do
    case $1 in
    --rheod | --rheoctl | --total)
        [ $# -ge 2 ] || { echo "run-chain.sh: $1 needs a value" >&2; exit 2; }
        opts+=("$1" "$2")
        shift 2
        ;;
    -h | --help) sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) echo "run-chain.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
    esac
done
[ $# -ge 1 ] || { echo "usage: run-chain.sh [--rheod PATH] [--rheoctl PATH] [--total K] POINTDIR..." >&2; exit 2; }
child=
stop=0
forward() {
    stop=$1
    [ -z "$child" ] || kill -"$2" "$child" 2> /dev/null
}
trap 'forward 143 TERM' TERM
trap 'forward 130 INT' INT
for pd in "$@"; do
    bash "$(dirname "${BASH_SOURCE[0]}")/run-point.sh" "${opts[@]}" "$pd" &
    child=$!
    # wait returns early when a signal arrives: wait again for the rung to finish its exit
    wait "$child"
    rc=$?
    while kill -0 "$child" 2> /dev/null; do
        wait "$child"
        rc=$?
    done
    child=
    [ "$stop" = 0 ] || exit "$stop"
    if [ "$rc" != 0 ]; then
        echo "run-chain.sh: ${pd##*/} failed (status $rc): the rungs after it wait for it" >&2
        exit 1
    fi
done
exit 0
}
