#!/usr/bin/env bash
# stress-ramp.sh: the flow curve under stress control, ramped up and down, beside the
# rate-controlled one on the same axes.
#
# usage: stress-ramp.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                       [--from SIGMA] [--to SIGMA] [--time 2000] [--mode ramp|steps]
#                       [--stresses "s1 s2 ..."] [--skip-strain 0.5] [--skip-time 500]
#                       [--measure-time 1000]
#                       [--bins 12] [--pre-rate 1e-3] [--tau T] [--gamma G] [--max R]
#                       [--rate-curve FILE | --rates "1e-2 3e-3 1e-3 3e-4"]
#                       [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#
# 1. The rate-controlled flow curve: FILE (a flow-curve.tsv of flow-curve.sh) with
#    --rate-curve, else flow-curve.sh is run here on the same sample at --rates into
#    DIR/rate/.
# 2. A new sample (unless --no-prepare), sheared at --pre-rate for --skip-strain so that
#    the motor starts from flow, then under stress control:
#    --mode ramp (the default): `ramp-stress FROM TO time=T log` up, then TO -> FROM down,
#      each recorded with `follow control` (a record every 20 steps); the records are
#      binned by target stress (--bins log bins over [FROM, TO]) and each bin gives the
#      mean stress, the mean rate and its scatter.  The ramp must be slow against the
#      motor (tens of tau_eff per bin) for a quasi-static curve; a fast ramp shows the
#      sample's lag as a loop between up and down.
#    --mode steps: for each stress of --stresses (default: --bins log-spaced in [FROM, TO])
#      up, then down: `set-stress S time=SKIP_TIME` (the transient; time, not strain: below
#      the yield stress the sample stops), `set-stress S time=MEASURE` (the window; the
#      motor keeps its state), `get-stress`: rate, rate_err.
#    FROM and TO default to the smallest and the largest stress of the rate-controlled curve.
#
# Output in DIR (default stress-ramp-phiPHI):
#   up.tsv, down.tsv       ramp mode: the control records (step time strain gdot sxy target
#                          sxy_f pstrain ptime motor)
#   curve-up.tsv, curve-down.tsv
#                          target sigma gdot gdot_err n motor_saturated (one row per bin or
#                          stress: mean stress, mean rate with its error (ramp: scatter in
#                          the bin / sqrt(n); steps: get-stress's rate_err), samples, and
#                          the fraction of them at the motor's ceiling or floor; ramp
#                          mode's gdot_err is a lower bound: successive records are
#                          correlated)
#   stress-ramp.gp, stress-ramp.png   sigma(gdot) log-log: rate control (points with error
#                          bars), stress control up and down (lines)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
FROM=
TO=
TIME=2000
MODE=ramp
STRESSES=
SKIP=0.5
SKIP_TIME=500
MEASURE=1000
BINS=12
PRE_RATE=1e-3
MOTOR=()
RATE_CURVE=
RATES="1e-2 3e-3 1e-3 3e-4"
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi          PHI"
    "--n            N"
    "--from         FROM"
    "--to           TO"
    "--time         TIME"
    "--mode         MODE"
    "--stresses     STRESSES"
    "--skip-strain  SKIP"
    "--skip-time    SKIP_TIME"
    "--measure-time MEASURE"
    "--bins         BINS"
    "--pre-rate     PRE_RATE"
    "--tau          MOTOR+tau="
    "--gamma        MOTOR+gamma="
    "--max          MOTOR+max="
    "--rate-curve   RATE_CURVE"
    "--rates        RATES"
    "--param        PARAMS+"
    "--out          OUT"
    "--no-prepare   PREPARE=0"
)
parse_options "$@"
case $MODE in ramp | steps) ;; *) die "--mode is ramp or steps, not $MODE" ;; esac
OUT=${OUT:-stress-ramp-phi$PHI}
mkdir -p "$OUT"
connect

# ---- 1. the rate-controlled curve ----
if [ -z "$RATE_CURVE" ]; then
    say "rate-controlled flow curve first (flow-curve.sh -> $OUT/rate)"
    args=("${CONN[@]}" --rheoctl "$RHEOCTL" --phi "$PHI" --n "$N" --rates "$RATES" --out "$OUT/rate")
    for p in "${PARAMS[@]}"; do args+=(--param "$p"); done
    [ "$PREPARE" = 1 ] || args+=(--no-prepare)
    "$(dirname "${BASH_SOURCE[0]}")/flow-curve.sh" "${args[@]}" || die "flow-curve.sh failed"
    RATE_CURVE=$OUT/rate/flow-curve.tsv
fi
[ -s "$RATE_CURVE" ] || die "no rate-controlled curve in $RATE_CURVE"
range=$(awk -F'\t' 'NR > 1 && $2 > 0 { if (lo == "" || $2 < lo) lo = $2; if ($2 > hi) hi = $2 }
    END { if (lo == "") exit 1; print lo, hi }' "$RATE_CURVE") ||
    die "$RATE_CURVE has no positive stress"
FROM=${FROM:-${range% *}}
TO=${TO:-${range#* }}
awk -v a="$FROM" -v b="$TO" 'BEGIN { exit !(a > 0 && b > a) }' ||
    die "need 0 < --from < --to (got $FROM, $TO)"

# ---- 2. stress control ----
setup_sample
say "phi=$PHI n=$N: stress control $FROM -> $TO -> $FROM ($MODE), motor ${MOTOR[*]:-defaults}"
ctl set-rate "$PRE_RATE" > /dev/null
run_wait strain="$SKIP"

HEADER='target\tsigma\tgdot\tgdot_err\tn\tmotor_saturated\n'

# bin RECORDS OUT: the control records binned by target into rows of curve-*.tsv
bin_records() {
    awk -F'\t' -v lo="$FROM" -v hi="$TO" -v bins="$BINS" -v OFS='\t' '
        NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        {
            t = $c["target"] + 0
            if (!(t > 0)) next
            b = int(log(t / lo) / log(hi / lo) * bins)
            if (b < 0) b = 0
            if (b >= bins) b = bins - 1
            n[b]++; st[b] += t; ss[b] += $c["sxy"]; g = $c["gdot"] + 0; sg[b] += g; sg2[b] += g * g
            if ($c["motor"] != "tracking") edge[b]++
        }
        END {
            for (b = 0; b < bins; b++) {
                if (n[b] < 2) continue
                m = sg[b] / n[b]; v = (sg2[b] - n[b] * m * m) / (n[b] - 1)
                print st[b] / n[b], ss[b] / n[b], m, sqrt(v > 0 ? v : 0) / sqrt(n[b]), n[b], edge[b] / n[b]
            }
        }' "$1" > "$2.rows"
    { printf '%b' "$HEADER"; cat "$2.rows"; } > "$2"
    rm -f "$2.rows"
}

# ramp_leg A B NAME: one ramp recorded into NAME.tsv and binned into curve-NAME.tsv
ramp_leg() {
    local log=$OUT/$3.events
    "$RHEOCTL" "${CONN[@]}" follow control every=20 \
        --then "ramp-stress $1 $2 time=$TIME log ${MOTOR[*]}" \
        --until-event finished,stopped,unstable > "$OUT/$3.tsv" 2> "$log" ||
        die "ramp $1 -> $2: recording failed: $(tail -n 3 "$log")"
    grep -q '^event finished' "$log" ||
        die "ramp $1 -> $2 did not finish: $(grep '^event' "$log" | tail -n 1)"
    grep '^event motor' "$log" | sed 's/^/  /' >&2 || true
    bin_records "$OUT/$3.tsv" "$OUT/curve-$3.tsv"
}

# step_leg NAME S...: set-stress plateaus into curve-NAME.tsv
step_leg() {
    local name=$1 s reply
    shift
    printf '%b' "$HEADER" > "$OUT/curve-$name.tsv"
    for s in "$@"; do
        ctl set-stress "$s" time="$SKIP_TIME" ${MOTOR[@]+"${MOTOR[@]}"} > /dev/null
        ctl wait > /dev/null
        ctl set-stress "$s" time="$MEASURE" > /dev/null
        ctl wait > /dev/null
        reply=$(ctl get-stress)
        printf '%s\n' "$reply" >> "$OUT/steps.log"
        printf '%s\n' "$reply" | awk -v s="$s" -v OFS='\t' '{
            for (i = 2; i <= NF; i++) { e = index($i, "="); if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1) }
            print s, v["sxy"], v["rate"], v["rate_err"], v["samples"], "nan"
        }' >> "$OUT/curve-$name.tsv"
        say "$(tail -n 1 "$OUT/curve-$name.tsv" | awk '{ printf "sigma_t=%s: gdot=%.4g +- %.2g (sigma %.4g)", $1, $3, $4, $2 }')"
    done
}

if [ "$MODE" = ramp ]; then
    ramp_leg "$FROM" "$TO" up
    ramp_leg "$TO" "$FROM" down
else
    list=${STRESSES:-$(awk -v a="$FROM" -v b="$TO" -v k="$BINS" 'BEGIN {
        for (j = 0; j < k; j++) printf "%.6g ", a * exp(log(b / a) * j / (k - 1)) }')}
    : > "$OUT/steps.log"
    # shellcheck disable=SC2046
    step_leg up $(rates_up "$list")
    # shellcheck disable=SC2046
    step_leg down $(rates_down "$list")
fi
ctl stop > /dev/null

GP=$OUT/stress-ramp.gp
# A stress the sample holds at rest (the motor arrested: mean rate 0 or below 1e-9) has no
# place on a log rate axis: it is drawn at the left edge, below the smallest rate measured.
XARR=$(awk -F'\t' 'NR > 1 && $1 > 0 { if (m == "" || $1 < m) m = $1 } END { if (m == "") m = 1e-6; printf "%.3g", m / 3 }' "$RATE_CURVE")
cat > "$GP" << EOF
# Flow curve under stress control against rate control (phi=$PHI, N=$N): gnuplot $GP
$(png_terminal 900 650)
set output '$OUT/stress-ramp.png'
set datafile separator tab
set title 'rheod, {/Symbol f} = $PHI, N = $N: rate control and stress control ($MODE)'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key top left
set xlabel 'shear rate {/Symbol g}dot (at the left edge: held at rest, the rate 0)'
set ylabel 'shear stress {/Symbol s}'
set xrange [$XARR / 2:*]
set arrow from $XARR * 1.6, graph 0 to $XARR * 1.6, graph 1 nohead dt 3 lc rgb '#888888'
plot '$RATE_CURVE' skip 1 using 1:2:3 with yerrorbars pt 7 ps 1.3 lc rgb '#1f77b4' title 'rate control', \\
     '$OUT/curve-up.tsv' skip 1 using (\$3 <= 1e-9 ? $XARR : 1/0):2 with points pt 8 ps 1.8 lc rgb '#d62728' title 'stress control, up: at rest', \\
     '$OUT/curve-down.tsv' skip 1 using (\$3 <= 1e-9 ? $XARR * 1.25 : 1/0):2 with points pt 10 ps 1.8 lc rgb '#2ca02c' title 'stress control, down: at rest', \\
     '$OUT/curve-up.tsv' skip 1 using 3:2:4 with xerrorbars pt 9 lc rgb '#d62728' title 'stress control, up', \\
     '' skip 1 using 3:2 with lines lc rgb '#d62728' notitle, \\
     '$OUT/curve-down.tsv' skip 1 using 3:2:4 with xerrorbars pt 11 lc rgb '#2ca02c' title 'stress control, down', \\
     '' skip 1 using 3:2 with lines lc rgb '#2ca02c' notitle
EOF
plot "$GP"
say "wrote $OUT/curve-up.tsv, $OUT/curve-down.tsv$([ -f "$OUT/stress-ramp.png" ] && echo " and $OUT/stress-ramp.png")"
