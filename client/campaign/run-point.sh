#!/usr/bin/env bash
# run-point.sh: one state point of a campaign, as one independent job: its own rheod on its
# own socket, writing into the point's directory.  run-campaign.sh makes the directory and
# hands this script to the engine; it can also be run by hand.
#
# usage: run-point.sh [--rheod PATH] [--rheoctl PATH] [--total K] POINTDIR
#
# POINTDIR/point.txt holds the point: one line of key=value words (docs/reproduction.md).
# The job:
#   rheod --socket (a temporary directory) --data-dir POINTDIR --log POINTDIR/rheod.log
#   set-n N; set-param seed=S PARAMS...; set-phi PHI; set-rate RATE; prepare
#   run strain=C; wait ... up to SKIP        (a checkpoint every C of strain)
#   reset-stats; set-series every=K; [corr-start every=KC bins=B width=W]
#   save (the checkpoint after the skip)
#   run strain=C; wait ... up to MEASURE     (a checkpoint every C; with `series` observed
#                                             the stress is streamed into series/)
#   get-stress, get-energy, get-hist (lin and log), get-corr  -> POINTDIR/result.txt
#   POINTDIR/done
# C is ckpt= of the point (a strain), or by default (ckpt=auto) the strain of about
# 2.4e9 particle-steps (two minutes of one core), whichever of skip and measure it divides.
# A rung of a ladder (from=PREV, set by run-campaign.sh for ladder=NAME) starts instead from
# PREV's final.h5 (copied here as start.h5, loaded, the rate set; PREV must be done) and
# its skip is the settling strain at the new rate.  With target_err=E the window ends early,
# at the first check (every tenth of measure, or checkpoint interval if shorter) after
# measure_min of strain where get-stress has sxy_err <= E |sxy| with an error it trusts
# (reliable=1, or samples >= 50 sxy_tau); measure is
# then the most it runs.  Every point ends with POINTDIR/final.h5, the state after its
# window (a rung removes its predecessor's once it has its own).
# K = ceil(measure steps / min(series capacity, series_entries=)) so that get-hist sees the
# whole window; the
# correlation is sampled corr_every= steps apart (default: 1000 samples over the window,
# at least 20 steps apart).  The stream of `series` takes a record every stream_every=
# steps (default: 2000 records over the window).
#
# Restart: each checkpoint is POINTDIR/ck-PHASE-I.h5 and POINTDIR/ckpt.state names the
# newest (phase, strain done in it, chunk index); the state file is replaced only after its
# checkpoint is complete, so an interrupted job (killed, rebooted, out of time) starts again
# with `load` of the newest checkpoint and goes on from there (a checkpoint that holds a
# programme, saved by hand during a run, is continued with `resume`).  A point with
# POINTDIR/done is not run again.  A failure leaves POINTDIR/failed with the reason and
# exits 1.
#
# Log of the job: POINTDIR/job.log; timing of each session (wall and CPU seconds of rheod,
# steps): POINTDIR/timing.txt.  On success one line on stdout:
#   done ID sigma=... +- ... (wall W s, cpu C s) [K/TOTAL]
set -euo pipefail
{ # all of the script is one compound command, read whole before it runs: editing the file
  # while it runs (a long campaign) cannot derail it
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

TOTAL=
while [ $# -gt 1 ]; do
    case $1 in
    --rheod) RHEOD=$2; shift 2 ;;
    --rheoctl) RHEOCTL=$2; shift 2 ;;
    --total) TOTAL=$2; shift 2 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option $1" ;;
    esac
done
case ${1:-} in -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;; esac
[ $# -eq 1 ] || die "usage: run-point.sh [--rheod PATH] [--rheoctl PATH] POINTDIR"
PD=$(cd "$1" && pwd) || die "no point directory $1"
ID=${PD##*/}
[ -f "$PD/point.txt" ] || die "$PD/point.txt missing"
if [ -f "$PD/done" ]; then
    echo "done $ID (already)"
    exit 0
fi
find_bins
SPEC=$(grep -v '^#' "$PD/point.txt" | head -n 1)
get_spec() { # the value of a key of the point (pure bash: jobs spawn few processes)
    local w
    for w in $SPEC; do
        if [[ $w == "$1="* ]]; then
            printf '%s\n' "${w#*=}"
            return
        fi
    done
}

PHI=$(get_spec phi)
RATE=$(get_spec rate)
N=$(get_spec n)
SEED=$(get_spec seed)
SKIP=$(get_spec skip)
MEASURE=$(get_spec measure)
OBSERVE=,$(get_spec observe),
CKPT=$(get_spec ckpt)
THREADS=$(get_spec threads)
FROM=$(get_spec from)
TARGET=$(get_spec target_err)
MMIN=$(get_spec measure_min)
PARAMS=()
for w in $SPEC; do
    k=${w%%=*}
    case " $CAMPAIGN_KEYS " in *" $k "*) ;; *) PARAMS+=("$w") ;; esac
done
observes() { case $OBSERVE in *,"$1",*) return 0 ;; *) return 1 ;; esac; }

LOG=$PD/job.log
STATE=$PD/ckpt.state
log() { printf '%s %s\n' "$(date '+%F %T')" "$*" >> "$LOG"; }
rm -f "$PD/failed"
fail() {
    log "FAILED: $*"
    printf '%s\n' "$*" > "$PD/failed"
    say "$ID: $*"
    exit 1
}

# ---- the daemon: a socket in a private temporary directory (paths must stay < 108 bytes)
SOCKDIR=$(mktemp -d "${TMPDIR:-/tmp}/rheod-camp.XXXXXX")
SOCK=$SOCKDIR/s
DPID=
T0=$(date +%s.%N)
STEP0=0
cpu_of() { # CPU seconds (user + system) of a live process
    awk -v hz="$(getconf CLK_TCK)" '{ sub(/.*\) /, ""); printf "%.3f\n", ($12 + $13) / hz }' \
        "/proc/$1/stat" 2> /dev/null || echo nan
}
CPU=nan
STEP1=
timing() { # one line per session into timing.txt
    local t1
    t1=$(date +%s.%N)
    printf 'session start=%s wall_s=%s cpu_s=%s steps=%s n=%s\n' "$(date -d "@${T0%.*}" '+%FT%T')" \
        "$(awk -v a="$T0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')" "$CPU" \
        "$(( ${STEP1:-$STEP0} - STEP0 ))" "$N" >> "$PD/timing.txt"
}
cleanup() {
    if [ -n "$DPID" ] && kill -0 "$DPID" 2> /dev/null; then
        [ "$CPU" != nan ] || CPU=$(cpu_of "$DPID")
        "$RHEOCTL" -q --socket "$SOCK" --timeout 5 shutdown > /dev/null 2>&1 || kill "$DPID" 2> /dev/null || true
        for _ in $(seq 60); do kill -0 "$DPID" 2> /dev/null || break; sleep 0.05; done
        kill -KILL "$DPID" 2> /dev/null || true
        wait "$DPID" 2> /dev/null || true
    fi
    [ -z "$DPID" ] || timing
    rm -rf "$SOCKDIR"
}
trap cleanup EXIT
trap 'log "interrupted"; exit 130' INT
trap 'log "terminated"; exit 143' TERM

"$RHEOD" --socket "$SOCK" --data-dir "$PD" --log "$PD/rheod.log" --threads "${THREADS:-1}" &
DPID=$!
echo "$DPID" > "$PD/rheod.pid"
for _ in $(seq 100); do
    "$RHEOCTL" -q --socket "$SOCK" --timeout 2 status > /dev/null 2>&1 && break
    kill -0 "$DPID" 2> /dev/null || fail "rheod exited at start (see $PD/rheod.log)"
    sleep 0.1
done

# ctl ARGS: one command, its reply in $R (the shell's own variable: no subshell, so a
# failure ends the job here); an err reply or a lost daemon fails the job.
R=
ctl() {
    if ! R=$("$RHEOCTL" -q --socket "$SOCK" "$@" 2>&1); then
        fail "rheoctl $*: $R"
    fi
}
kv() { # kv KEY REPLY: the value of KEY in the first line of a reply
    local w
    for w in ${2%%$'\n'*}; do
        if [[ $w == "$1="* ]]; then
            printf '%s\n' "${w#*=}"
            return
        fi
    done
}
calc() { awk "BEGIN { printf \"%.17g\\n\", $* }"; }
lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b * (1 - 1e-9)) }'; }
min() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.17g\n", a < b ? a : b }'; }

# ---- where to start: the newest checkpoint, or a new sample
PHASE=skip
DONE=0
CHUNK=0
resumed=0
if [ -f "$STATE" ]; then
    st="x $(cat "$STATE")"
    ckfile=$(kv file "$st")
    if reply=$("$RHEOCTL" -q --socket "$SOCK" load "$ckfile" 2>&1); then
        PHASE=$(kv phase "$st")
        DONE=$(kv "done" "$st")
        CHUNK=$(kv chunk "$st")
        resumed=1
        log "resumed from $ckfile: phase=$PHASE done=$DONE chunk=$CHUNK ($reply)"
        # this runner saves between programmes; a checkpoint saved during one (by hand)
        # holds it paused: finish it first
        if [ "$(kv state "$reply")" = paused ]; then
            ctl resume
            ctl wait
            log "finished the programme held by the checkpoint: $R"
        fi
    else
        log "checkpoint $ckfile unusable, starting again: $reply"
        rm -f "$STATE" "$PD"/ck-*.h5
    fi
fi
if [ $resumed = 0 ] && [ -n "$FROM" ]; then
    # a rung of a ladder: the state the previous rung ended in, at this rate (the
    # parameters are the previous rung's: the ladder's points share them)
    rm -rf "$PD/series" "$PD"/ck-*.h5 "$PD/series.tsv" "$PD/window.txt"
    prev=$PD/../$FROM
    [ -f "$prev/done" ] || fail "the previous rung $FROM is not done"
    [ -f "$prev/final.h5" ] || fail "the previous rung $FROM left no final.h5 to continue from"
    cp "$prev/final.h5" "$PD/start.h5.tmp"
    mv -f "$PD/start.h5.tmp" "$PD/start.h5"
    ctl load start.h5
    log "continued from $FROM: $R"
    rm -f "$PD/start.h5"
    ctl corr-stop
    ctl set-rate "$RATE"
elif [ $resumed = 0 ]; then
    rm -rf "$PD/series" "$PD"/ck-*.h5 "$PD/series.tsv" "$PD/window.txt"
    log "new sample: $SPEC"
    ctl set-n "$N"
    ctl set-param seed="$SEED" "${PARAMS[@]}"
    ctl set-phi "$PHI"
    ctl set-rate "$RATE"
    ctl prepare
fi
ctl status
STEP0=$(kv step "$R")
ctl get-param dt
DT=$(kv dt "$R")
steps_of() { awk "BEGIN { printf \"%.0f\\n\", $1 / ($RATE * $DT) }"; }

# the strain between checkpoints
if [ -z "$CKPT" ] || [ "$CKPT" = auto ]; then
    CKPT=$(calc "2.4e9 / $N * $RATE * $DT")
fi
# checkpoint PHASE DONE CHUNK: save, then point the state file at it, then drop older ones
checkpoint() {
    local f="ck-$1-$3.h5" step old
    ctl save "$f"
    step=$(kv step "$R")
    printf 'phase=%s done=%s chunk=%s file=%s step=%s\n' "$1" "$2" "$3" "$f" "$step" > "$STATE.tmp"
    mv -f "$STATE.tmp" "$STATE"
    for old in "$PD"/ck-*.h5; do
        [ "$old" = "$PD/$f" ] || rm -f "$old"
    done
    log "checkpoint $f (phase=$1 done=$2 step=$step)"
}
# run_chunk STRAIN: one programme of STRAIN at the rate, to its end
run_chunk() {
    ctl run strain="$1"
    ctl wait
    [ "$(kv finished "$R")" = 1 ] || fail "run strain=$1 did not finish: $R"
}

# ---- the transient
while [ "$PHASE" = skip ] && lt "$DONE" "$SKIP"; do
    d=$(min "$CKPT" "$(calc "$SKIP - $DONE")")
    run_chunk "$d"
    DONE=$(calc "$DONE + $d")
    CHUNK=$((CHUNK + 1))
    log "skip: strain $DONE of $SKIP"
    if lt "$DONE" "$SKIP"; then checkpoint skip "$DONE" "$CHUNK"; fi
done

# ---- the measurement window
MSTEPS=$(steps_of "$MEASURE")
if [ "$PHASE" = skip ]; then
    ctl reset-stats
    ctl set-series every=1
    cap=$(kv capacity "$R")
    SE=$(get_spec series_every)
    # the series covers the window in at most series_entries entries (default: as many as
    # the daemon keeps), each the mean of SE steps
    SN=$(get_spec series_entries)
    [ -z "$SN" ] || cap=$(min "$cap" "$SN")
    [ -n "$SE" ] || SE=$(awk -v s="$MSTEPS" -v c="$cap" 'BEGIN { k = int(s / c); if (k * c < s) k++; print (k < 1) ? 1 : k }')
    ctl set-series every="$SE"
    if observes corr; then
        CE=$(get_spec corr_every)
        [ -n "$CE" ] || CE=$(awk -v s="$MSTEPS" 'BEGIN { k = int(s / 1000); print (k < 20) ? 20 : k }')
        CB=$(get_spec corr_bins)
        CW=$(get_spec corr_width)
        ctl corr-start every="$CE" bins="${CB:-100}" width="${CW:-1}"
    fi
    printf 'series_every=%s corr_every=%s\n' "$SE" "${CE:-none}" > "$PD/window.txt"
    PHASE=measure
    DONE=0
    CHUNK=0
    checkpoint measure 0 0
fi
WINDOW=$(cat "$PD/window.txt" 2> /dev/null || echo "series_every=? corr_every=?")
SEV=$(get_spec stream_every)
[ -n "$SEV" ] || SEV=$(awk -v s="$MSTEPS" 'BEGIN { k = int(s / 2000); print (k < 1) ? 1 : k }')
# with an error target the window is run in tenths (or checkpoint intervals, if shorter)
# and ends at the first one after measure_min whose relative error of sxy is at or below
# the target; without one, it runs to measure
CHK=$CKPT
[ -z "$TARGET" ] || CHK=$(min "$CKPT" "$(calc "$MEASURE / 10")")
[ -n "$MMIN" ] || MMIN=$MEASURE
REACHED=0
target_reached() { # after a chunk: is the window long enough and its error small enough?
    [ -n "$TARGET" ] && ! lt "$DONE" "$MMIN" || return 1
    ctl get-stress
    # the error is trusted when the blocking test converged (reliable=1) or the window
    # spans at least 50 correlation times of sxy (the error's own error is then ~15%)
    awk -v s="$(kv sxy "$R")" -v e="$(kv sxy_err "$R")" -v t="$TARGET" -v ok="$(kv reliable "$R")" \
        -v n="$(kv samples "$R")" -v tau="$(kv sxy_tau "$R")" \
        'BEGIN { trusted = ok == 1 || (n != "" && tau != "" && n + 0 >= 50 * tau)
                 exit !(trusted && s != "" && e != "" && s != 0 && e >= 0 && e <= t * (s < 0 ? -s : s)) }'
}
while lt "$DONE" "$MEASURE"; do
    d=$(min "$CHK" "$(calc "$MEASURE - $DONE")")
    if observes series; then
        mkdir -p "$PD/series"
        sf=$PD/series/$(printf '%04d' "$CHUNK").tsv
        "$RHEOCTL" --socket "$SOCK" follow stress every="$SEV" --then "run strain=$d" \
            --until-event finished,stopped,unstable > "$sf.tmp" 2> "$PD/series/events.log" ||
            fail "follow stress during run strain=$d failed: $(tail -n 2 "$PD/series/events.log")"
        grep -q '^event finished' "$PD/series/events.log" ||
            fail "run strain=$d did not finish: $(tail -n 2 "$PD/series/events.log")"
        mv -f "$sf.tmp" "$sf"
    else
        run_chunk "$d"
    fi
    DONE=$(calc "$DONE + $d")
    CHUNK=$((CHUNK + 1))
    log "measure: strain $DONE of $MEASURE"
    if target_reached; then
        REACHED=1
        log "measure: the error target $TARGET reached at strain $DONE: $R"
        break
    fi
    if lt "$DONE" "$MEASURE"; then checkpoint measure "$DONE" "$CHUNK"; fi
done
# a resumed job that had stopped at its target between its last checkpoint and its end
# is measured on from that checkpoint, and stops at the same place (the same chunks)

# ---- the replies
HB=$(get_spec hist_bins)
XMIN=$(get_spec corr_xmin)
{
    echo "# rheod campaign point $ID"
    echo "# point $SPEC"
    echo "# resumed=$resumed ckpt_strain=$CKPT dt=$DT $WINDOW stream_every=$SEV"
    echo "# window strain=$DONE max=$MEASURE target_err=${TARGET:-none} reached=$REACHED from=${FROM:-none}"
    echo "# made by $("$RHEOD" --version 2>&1 | head -n 1), scripts of commit $(source_commit)"
    for cmd in status get-param get-stress get-energy; do
        ctl "$cmd"
        printf '> %s\n%s\n' "$cmd" "$R"
    done
    if observes hist; then
        ctl get-hist sxy bins="${HB:-40}" log
        printf '> get-hist sxy bins=%s log\n%s\n' "${HB:-40}" "$R"
        ctl get-hist sxy bins="${HB:-40}"
        printf '> get-hist sxy bins=%s\n%s\n' "${HB:-40}" "$R"
    fi
    if observes corr; then
        ctl get-corr xmin="${XMIN:-1}"
        printf '> get-corr xmin=%s\n%s\n' "${XMIN:-1}" "$R"
    fi
} > "$PD/result.txt.tmp"
mv -f "$PD/result.txt.tmp" "$PD/result.txt"
if observes series && [ -d "$PD/series" ]; then
    # one table: the header once, the chunks in order
    awk 'FNR == 1 && NR > 1 { next } { print }' "$PD"/series/[0-9]*.tsv > "$PD/series.tsv"
fi
# the state the window ended in, for the next rung of a ladder (or a look later); the
# previous rung's is no longer needed once this one has its own
ctl save final.h5
ctl status
STEP1=$(kv step "$R")
CPU=$(cpu_of "$DPID")
rm -f "$PD"/ck-*.h5 "$STATE"
date '+%FT%T' > "$PD/done"
log "done"
# only once this rung is done: until then a rerun may still need to start it from there
[ -z "$FROM" ] || rm -f "$PD/../$FROM/final.h5"

sigma=$(awk '/^> get-stress/ { getline; for (i = 2; i <= NF; i++) { e = index($i, "=")
    v[substr($i, 1, e - 1)] = substr($i, e + 1) }; printf "%.4g +- %.2g", v["sxy"], v["sxy_err"]; exit }' \
    "$PD/result.txt")
ndone=$(find "$PD/.." -mindepth 2 -maxdepth 2 -name 'done' | wc -l)
wall=$(awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
echo "done $ID sigma=$sigma (wall $wall s, cpu $CPU s)${TOTAL:+ [$ndone/$TOTAL]}"
exit 0
}
