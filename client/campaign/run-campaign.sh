#!/usr/bin/env bash
# run-campaign.sh: run every state point of a campaign file, each as an independent job.
#
# usage: run-campaign.sh CAMPAIGN [--jobs J] [--out DIR] [--engine parallel|local|slurm]
#                        [--sbatch-args "OPTIONS"] [--detach] [--bin BUILD/bin] [--dry-run]
#                        [--only REGEX]
#
# CAMPAIGN is a campaign file (campaigns/*.txt; the format is in docs/reproduction.md).
# Its points are expanded (rates=a,b,c and phis=a,b,c give one point per value), their
# parameters are checked against a short-lived rheod, and each point gets its directory
# DIR/points/ID/ with point.txt.  Every point without a `done` marker becomes one job line
#   run-point.sh --rheod ... --rheoctl ... --total M DIR/points/ID
# in DIR/jobs.txt, the most expensive first (estimated particle-steps: n (skip + measure) /
# (rate dt)), and the engine runs them:
#   --engine parallel   GNU parallel, J jobs at a time (default; J defaults to the cores)
#   --engine local      one after the other
#   --engine slurm      one Slurm job array, a task per line, J at a time (default: as
#                       Slurm schedules); --sbatch-args "--partition=... --account=..."
#                       (or $RHEOD_SBATCH_ARGS) passes site options to sbatch; it waits for
#                       the array unless --detach, which prints the array id and returns
#                       (engine-slurm.sh --help, docs/reproduction.md "Running on a cluster")
# --only REGEX runs just the points whose ID (DIR/points/ID) matches the extended regular
# expression, and the rungs above them on their ladders that are not done yet (a rung starts
# from the state of the one above it): the cheap part of a long campaign first, or one
# ladder (--dry-run then lists the matching points and their cost alone).  A regex that selects no point is an error; the campaign's other points stay as
# they are, and the exit status and the "not done" count are those of the whole campaign.
# Each job starts its own rheod (on a socket of its own, data directory DIR/points/ID)
# and checkpoints as it goes (run-point.sh --help).  Running the same command again skips
# the finished points and continues the interrupted ones from their last checkpoint.
# A point directory whose point.txt differs from the campaign's line is an error: the
# result there would not be of this campaign (use another --out or remove that directory).
#
# DIR (default out/campaign-NAME of this source tree, installed: of the current directory;
# NAME the campaign file's name without .txt) gets
# campaign.txt (a copy), points.tsv (ID and expanded point), jobs.txt, joblog.txt,
# run.log (one line per invocation: wall time, CPU time of the points run), and, from
# collect.sh, results.tsv.  --dry-run checks the parameters against rheod as a run does,
# prints the points and the estimated cost and stops.
# Binaries: --bin DIR, else $RHEOD and $RHEOCTL, else PATH, else build/bin of the tree.
# Exit status: 0 when every point is done, 1 otherwise.
set -euo pipefail
{ # all of the script is one compound command, read whole before it runs: editing the file
  # while it runs (a long campaign) cannot derail it
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
HERE=$CAMPAIGN_LIB_DIR

CAMPAIGN=
JOBS=
OUT=
ENGINE=parallel
BIN=
DRY=0
DETACH=0
ONLY=
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --dry-run) DRY=1; shift; continue ;;
    --detach) DETACH=1; shift; continue ;;
    --jobs | --out | --engine | --bin | --sbatch-args | --only)
        [ $# -ge 2 ] || die "$1 needs a value"
        case $1 in
        --jobs) JOBS=$2 ;;
        --out) OUT=$2 ;;
        --engine) ENGINE=$2 ;;
        --bin) BIN=$2 ;;
        --only) ONLY=$2 ;;
        --sbatch-args) export RHEOD_SBATCH_ARGS=$2 ;;
        esac
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *)
        [ -z "$CAMPAIGN" ] || die "one campaign file at a time"
        CAMPAIGN=$1
        shift
        ;;
    esac
done
[ -n "$CAMPAIGN" ] || die "usage: run-campaign.sh CAMPAIGN [--jobs J] [--out DIR] [--engine parallel|local|slurm]"
[ -f "$CAMPAIGN" ] || die "no campaign file $CAMPAIGN"
case $ENGINE in parallel | local | slurm) ;; *) die "--engine: parallel, local or slurm, not $ENGINE" ;; esac
[ $DETACH = 0 ] || [ "$ENGINE" = slurm ] || die "--detach: only with --engine slurm"
[ $DETACH = 0 ] || export RHEOD_SLURM_DETACH=1
[ -z "$ONLY" ] || require_ere --only "$ONLY"
# selected ID: the point is one --only runs (every point without --only)
selected() { [ -z "$ONLY" ] || [[ $1 =~ $ONLY ]]; }
[ -z "$JOBS" ] || [[ $JOBS =~ ^[1-9][0-9]*$ ]] || die "--jobs: a positive number, not $JOBS"
NAME=$(basename "$CAMPAIGN" .txt)
OUT=${OUT:-$CAMPAIGN_OUT_DIR/campaign-$NAME}
find_bins "$BIN"

POINTS_TMP=$(mktemp)
PROBE=
stop_probe() {
    if [ -n "$PROBE" ]; then
        "$RHEOCTL" -q --socket "$PROBE/s" --timeout 5 shutdown > /dev/null 2>&1 || true
        wait 2> /dev/null || true
        rm -rf "$PROBE"
        PROBE=
    fi
}
cleanup() {
    rm -f "$POINTS_TMP"
    stop_probe
}
trap cleanup EXIT
expand_campaign "$CAMPAIGN" > "$POINTS_TMP" || die "$CAMPAIGN: not a valid campaign"
M=$(wc -l < "$POINTS_TMP")
[ "$M" -gt 0 ] || die "$CAMPAIGN has no points"

# ---- the parameters, checked once per distinct set against a short-lived rheod (the dry
# run too: a misspelt key is found before the hours are planned)
PROBE=$(mktemp -d "${TMPDIR:-/tmp}/rheod-probe.XXXXXX")
"$RHEOD" --socket "$PROBE/s" --data-dir "$PROBE" --log "$PROBE/log" &
for _ in $(seq 50); do
    "$RHEOCTL" -q --socket "$PROBE/s" --timeout 2 status > /dev/null 2>&1 && break
    sleep 0.1
done
declare -A checked
while IFS=$'\t' read -r id spec; do
    params=()
    for w in $spec; do
        k=${w%%=*}
        case " $CAMPAIGN_KEYS " in *" $k "*) ;; *) params+=("$w") ;; esac
    done
    for cmd in "set-n $(spec_get n "$spec")" "set-phi $(spec_get phi "$spec")" \
        "set-rate $(spec_get rate "$spec")" "set-param seed=$(spec_get seed "$spec") ${params[*]}"; do
        [ -z "${checked[$cmd]:-}" ] || continue
        checked[$cmd]=1
        # shellcheck disable=SC2086 # the words of the command
        msg=$("$RHEOCTL" -q --socket "$PROBE/s" --timeout 10 $cmd 2>&1) ||
            die "point $id: rheod refuses '$cmd': $msg"
    done
done < "$POINTS_TMP"
stop_probe

# ---- the cost, and the dry run
total=0
nsel=0
while IFS=$'\t' read -r id spec; do
    selected "$id" || continue
    [ $DRY = 0 ] || printf '%s\t%s\n' "$id" "$spec"
    nsel=$((nsel + 1))
    c=$(point_cost "$spec")
    total=$(awk -v a="$total" -v b="$c" 'BEGIN { printf "%.6g", a + b }')
done < "$POINTS_TMP"
[ "$nsel" -gt 0 ] || die "--only $ONLY: no point of $NAME matches (the IDs: --dry-run without --only)"
# Estimates use 4.5e7 particle-steps per CPU-second: what one rheod job of the paper and
# finite-size campaigns measured at N = 1000 and 4900 (4.3-5.2e7; about 3e7 on the short
# points at 1e-2, where the preparation weighs), docs/reproduction.md.
if [ $DRY = 1 ]; then
    awk -v t="$total" -v m="$nsel" 'BEGIN { printf "%d points, %.3g particle-steps: %.2g core-hours at 4.5e7 particle-steps/s\n", m, t, t / 4.5e7 / 3600 }'
    exit 0
fi

# ---- the point directories
{ mkdir -p "$OUT/points" 2> /dev/null && [ -w "$OUT" ] && [ -w "$OUT/points" ]; } || die "cannot write the campaign directory $OUT"
OUT=$(cd "$OUT" && pwd)
exec 9> "$OUT/.lock"
if command -v flock > /dev/null 2>&1; then
    flock -n 9 || die "another run-campaign.sh is running on $OUT"
fi
cp "$CAMPAIGN" "$OUT/campaign.txt"
cp "$POINTS_TMP" "$OUT/points.tsv"
changed=()
while IFS=$'\t' read -r id spec; do
    pd=$OUT/points/$id
    if [ -f "$pd/point.txt" ]; then
        [ "$(grep -v '^#' "$pd/point.txt" | head -n 1)" = "$spec" ] || changed+=("$id")
    else
        mkdir -p "$pd"
        printf '# from %s\n%s\n' "$CAMPAIGN" "$spec" > "$pd/point.txt"
    fi
done < "$POINTS_TMP"
if [ ${#changed[@]} -gt 0 ]; then
    for id in "${changed[@]}"; do
        say "$OUT/points/$id/point.txt: $(grep -v '^#' "$OUT/points/$id/point.txt" | head -n 1)"
        say "  the campaign now says: $(awk -F'\t' -v i="$id" '$1 == i { print $2 }' "$POINTS_TMP")"
    done
    die "${#changed[@]} point(s) changed since they were run here: use another --out, or remove those directories"
fi

# ---- the jobs: the points not done, most expensive first; the rungs of a ladder (points
# with from=) are one job from its first rung not done to its end (with --only: to its
# last selected rung), run-chain.sh
JOBFILE=$OUT/jobs.txt
: > "$JOBFILE"
rm -f "$JOBFILE.tmp"
left=0
ndone=0
torun=0
declare -A head cost rungs pcost sel
heads=()
while IFS=$'\t' read -r id spec; do
    from=$(spec_get from "$spec")
    if [ -n "$from" ]; then
        h=${head[$from]}
        rungs[$h]+=" $id"
    else
        h=$id
        heads+=("$id")
        rungs[$h]=$id
    fi
    head[$id]=$h
    ! selected "$id" || sel[$id]=1
    [ ! -f "$OUT/points/$id/done" ] || { ndone=$((ndone + 1)); continue; }
    pcost[$id]=$(point_cost "$spec")
done < "$POINTS_TMP"
for h in "${heads[@]}"; do
    # the chain starts at its first rung not done and ends at its last selected rung
    dirs=()
    n=0
    c=0
    for id in ${rungs[$h]}; do
        [ ${#dirs[@]} -gt 0 ] || [ ! -f "$OUT/points/$id/done" ] || continue
        dirs+=("$OUT/points/$id")
        c=$(awk -v a="$c" -v b="${pcost[$id]}" 'BEGIN { printf "%.6g", a + b }')
        [ -z "${sel[$id]:-}" ] || { n=${#dirs[@]}; cost[$h]=$c; }
    done
    [ "$n" -gt 0 ] || continue
    dirs=("${dirs[@]:0:n}")
    torun=$((torun + n))
    left=$(awk -v a="$left" -v b="${cost[$h]}" 'BEGIN { printf "%.6g", a + b }')
    if [ "${rungs[$h]}" = "$h" ]; then
        job=$(printf '%q ' bash "$HERE/run-point.sh" --rheod "$RHEOD" --rheoctl "$RHEOCTL" --total "$M" "${dirs[@]}")
    else
        job=$(printf '%q ' bash "$HERE/run-chain.sh" --rheod "$RHEOD" --rheoctl "$RHEOCTL" --total "$M" "${dirs[@]}")
    fi
    printf '%s\t%s\n' "${cost[$h]}" "$job" >> "$JOBFILE.tmp"
done
if [ -f "$JOBFILE.tmp" ]; then
    sort -t $'\t' -k1,1 -g -r "$JOBFILE.tmp" | cut -f 2- > "$JOBFILE"
    rm -f "$JOBFILE.tmp"
fi
njobs=$(grep -c . "$JOBFILE" || true)
say "$NAME: $M points, $ndone done, $torun to run in $njobs job(s) ($(awk -v t="$left" -v j="${JOBS:-$(nproc)}" -v e="$ENGINE" -v g="$JOBS" \
    'BEGIN { if (e == "local") j = 1; if (e == "slurm" && g == "") j = "as many as Slurm schedules"; printf "%.3g particle-steps, about %.2g core-hours at 4.5e7/s, %s at a time", t, t / 4.5e7 / 3600, j }')) -> $OUT"

# ---- run them
START_ISO=$(date '+%FT%T')
T0=$(date +%s.%N)
rc=0
if [ "$njobs" -gt 0 ]; then
    "$HERE/engine-$ENGINE.sh" "$JOBFILE" ${JOBS:+--jobs "$JOBS"} --joblog "$OUT/joblog.txt" 9>&- || rc=$?
    # the Slurm engine says 255 when it submitted nothing (the reason is above)
    [ "$ENGINE" != slurm ] || [ "$rc" != 255 ] || die "nothing was submitted to Slurm"
    [ $DETACH = 0 ] || exit 0
fi
WALL=$(awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
# CPU seconds of the rheods of the sessions that started in this invocation
CPU=$(cat "$OUT"/points/*/timing.txt 2> /dev/null | awk -v s="$START_ISO" '
    { for (i = 2; i <= NF; i++) { e = index($i, "="); v[substr($i, 1, e - 1)] = substr($i, e + 1) }
      if (v["start"] >= s && v["cpu_s"] != "nan") c += v["cpu_s"] }
    END { printf "%.1f", c }')
ndone=$(find "$OUT/points" -mindepth 2 -maxdepth 2 -name 'done' | wc -l)
J=${JOBS:-$(nproc)}
[ "$ENGINE" != local ] || J=1
[ "$ENGINE" != slurm ] || J=${JOBS:-all}
line="$(date '+%FT%T') $NAME engine=$ENGINE jobs=$J ran=$torun wall_s=$WALL cpu_s=$CPU done=$ndone/$M"
echo "$line" >> "$OUT/run.log"
say "$line"
"$HERE/collect.sh" "$OUT" || rc=1
if [ "$ndone" -lt "$M" ]; then
    for f in "$OUT"/points/*/failed; do
        [ -f "$f" ] && say "failed: $(basename "$(dirname "$f")"): $(cat "$f")"
    done
    say "$((M - ndone)) point(s) not done: run the same command again to continue them"
    exit 1
fi
[ "$rc" = 0 ] || exit 1
exit 0
}
