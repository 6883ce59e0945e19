#!/usr/bin/env bash
# thixotropy-3itt.sh: the three-interval thixotropy test (3ITT) of rheod's sample: a low
# load (interval 1, the reference), a high shear rate that breaks the structure
# (interval 2), the low load again (interval 3, the recovery); the viscosity (or G') against
# time, and the recovery percentage at stated times after interval 3 begins.
#
# usage: thixotropy-3itt.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.85] [--n 400]
#                           [--mode rot|osc] [--low-rate 1e-3] [--high-rate 1e-2]
#                           [--t1 1000] [--t2 100] [--t3 1000] [--points 10]
#                           [--amplitude 1e-3] [--freq 0.2] [--point-cycles 2]
#                           [--at "50 100 500 1000"] [--ref-points 3]
#                           [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#
# A new sample (set-n, set-param, set-phi, prepare; --no-prepare keeps the daemon's), then
#   --mode rot (rotation - rotation - rotation, the default): set-rate LOW for T1,
#     set-rate HIGH for T2, set-rate LOW for T3; each interval is cut into --points
#     measuring points (reset-stats; run time=T/points; wait; get-stress): the viscosity
#     eta = sigma/gdot of each point with get-stress's error (block averaging within the
#     point; reliable=0 in the log says the point was short for it).
#   --mode osc (oscillation - rotation - oscillation): intervals 1 and 3 oscillate at
#     --amplitude (inside the linear range: amplitude-sweep.sh) and --freq, one measuring
#     point every --point-cycles cycles (oscillate ... cycles=K skip=0; get-moduli: G' and
#     G'' with the scatter of the K cycles as their error); interval 2 is the rotation at
#     HIGH as above.  The number of points in an oscillation interval is T / (K 2pi/omega)
#     (at least 1).
# Times are in simulation time units (sqrt(rho d^2/k_n)), rates per time unit, stresses in
# k_n (docs/model.md).  Each point is plotted at the middle of its window.
#
# Analysis (thixotropy-3itt.txt, key=value lines):
#   ref, ref_err        the reference: the mean of the last --ref-points points of interval
#                       1 (eta, or G' with --mode osc); its error is the larger of the
#                       propagated point errors and the standard error of those points
#   ref_scatter         the standard deviation of those points: the point-to-point
#                       scatter, the floor of a single point's error in the recovery (a
#                       short point's own error bar, from within its window, misses the
#                       slow fluctuations of a small sample)
#   high, high_err      the mean of interval 2 (eta at the high rate)
#   recovery_T, recovery_T_err   for each T of --at: 100 x the value of the measuring point
#                       of interval 3 whose window holds the time T after interval 3
#                       began (the last point for T = T3), over ref; the point's time is
#                       t_recovery_T; the error combines the point's (at least
#                       ref_scatter) and ref_err
#   stress_bound        rot mode: 100 x the largest mean stress of an interval-2 point over
#                       the reference stress (eta_ref x LOW): the ceiling the recovery of
#                       an athermal sample without ageing can reach (after the step down
#                       its stress relaxes from the high-rate value)
#
# Output in DIR (default thixotropy-3itt-phiPHI):
#   thixotropy-3itt.tsv  interval kind t t_in value value_err sxy sxy_err gpp gpp_err
#                        (kind rot: value = eta; kind osc: value = G', gpp = G'';
#                        t from the start of interval 1, t_in from that of the interval)
#   thixotropy-3itt.log  every get-stress / get-moduli reply, after "interval=I t=T"
#   thixotropy-3itt.txt  the analysis above
#   thixotropy-3itt.gp, thixotropy-3itt.png   the value against time (log y), the three
#                        intervals shaded, the reference and the recovery points marked
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.85
N=400
MODE=rot
LOW=1e-3
HIGH=1e-2
T1=1000
T2=100
T3=1000
POINTS=10
AMP=1e-3
FREQ=0.2
PCYC=2
AT=
REF_POINTS=3
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi          PHI"
    "--n            N"
    "--mode         MODE"
    "--low-rate     LOW"
    "--high-rate    HIGH"
    "--t1           T1"
    "--t2           T2"
    "--t3           T3"
    "--points       POINTS"
    "--amplitude    AMP"
    "--freq         FREQ"
    "--point-cycles PCYC"
    "--at           AT"
    "--ref-points   REF_POINTS"
    "--param        PARAMS+"
    "--out          OUT"
    "--no-prepare   PREPARE=0"
)
parse_options "$@"
case $MODE in rot | osc) ;; *) die "--mode is rot or osc (got '$MODE')" ;; esac
need_number --phi "$PHI"
need_number --n "$N" int
need_number --low-rate "$LOW"
need_number --high-rate "$HIGH"
need_number --t1 "$T1"
need_number --t2 "$T2"
need_number --t3 "$T3"
need_number --points "$POINTS" int
need_number --amplitude "$AMP"
need_number --freq "$FREQ"
need_number --point-cycles "$PCYC" int
need_number --ref-points "$REF_POINTS" int
AT=${AT:-$(awk -v t="$T3" 'BEGIN { printf "%g %g %g %g", t / 20, t / 10, t / 2, t }')}
for t in $AT; do
    need_number "--at time" "$t"
    awk -v t="$t" -v t3="$T3" 'BEGIN { exit !(t <= t3 * (1 + 1e-12)) }' ||
        die "--at time $t is after the end of interval 3 (--t3 $T3)"
done
awk -v a="$LOW" -v b="$HIGH" 'BEGIN { exit !(b > a) }' ||
    die "--high-rate ($HIGH) must be above --low-rate ($LOW)"
[ "$MODE" = osc ] || [ "$REF_POINTS" -le "$POINTS" ] ||
    die "--ref-points ($REF_POINTS) exceeds the --points of interval 1 ($POINTS)"
OUT=${OUT:-thixotropy-3itt-phi$PHI}

connect
[ "$MODE" = rot ] || check_osc "$AMP" "$FREQ"
setup_sample
mkdir -p "$OUT"
TSV=$OUT/thixotropy-3itt.tsv
LOG=$OUT/thixotropy-3itt.log
TXT=$OUT/thixotropy-3itt.txt
say "phi=$PHI n=$N mode=$MODE: intervals $T1, $T2, $T3 -> $OUT"

printf 'interval\tkind\tt\tt_in\tvalue\tvalue_err\tsxy\tsxy_err\tgpp\tgpp_err\n' > "$TSV.tmp"
: > "$LOG"
T0=0 # start of the interval, from the start of interval 1

# rot_interval I RATE T: --points windows at RATE.
rot_interval() {
    local i=$1 rate=$2 len=$3 w k reply
    w=$(awk -v t="$len" -v n="$POINTS" 'BEGIN { printf "%.10g", t / n }')
    ctl set-rate "$rate" > /dev/null
    for ((k = 0; k < POINTS; k++)); do
        ctl reset-stats > /dev/null
        run_wait time="$w"
        reply=$(ctl get-stress)
        local tin
        tin=$(awk -v k=$k -v w="$w" 'BEGIN { printf "%.10g", (k + 0.5) * w }')
        printf 'interval=%s t=%s %s\n' "$i" "$tin" "$reply" >> "$LOG"
        printf '%s\n' "$reply" | awk -v i="$i" -v t0="$T0" -v tin="$tin" -v OFS='\t' '
            function num(s) { return s ~ /^[-+]?[0-9.]/ ? s + 0 : "nan" }
            { for (j = 2; j <= NF; j++) { e = index($j, "="); if (e > 1) v[substr($j, 1, e - 1)] = substr($j, e + 1) }
              print i, "rot", t0 + tin, tin, num(v["eta"]), num(v["eta_err"]), num(v["sxy"]), num(v["sxy_err"]), "nan", "nan" }' \
            >> "$TSV.tmp"
    done
    T0=$(awk -v a="$T0" -v b="$len" 'BEGIN { printf "%.10g", a + b }')
}

# osc_interval I T: measuring points of --point-cycles cycles each.
osc_interval() {
    local i=$1 len=$2 reply period np k tin
    reply=$(osc_point "$AMP" "$FREQ" "$PCYC" 0)
    period=$(kv freq "$reply" | awk '{ printf "%.10g", 2 * 3.141592653589793 / $1 }')
    np=$(awk -v t="$len" -v p="$period" -v k="$PCYC" 'BEGIN { n = int(t / (k * p) + 1e-9); print n < 1 ? 1 : n }')
    for ((k = 0; k < np; k++)); do
        [ "$k" = 0 ] || reply=$(osc_point "$AMP" "$FREQ" "$PCYC" 0)
        tin=$(awk -v k=$k -v p="$period" -v c="$PCYC" 'BEGIN { printf "%.10g", (k + 0.5) * c * p }')
        printf 'interval=%s t=%s %s\n' "$i" "$tin" "$reply" >> "$LOG"
        printf '%s\n' "$reply" | awk -v i="$i" -v t0="$T0" -v tin="$tin" -v OFS='\t' '
            function num(s) { return s ~ /^[-+]?[0-9.]/ ? s + 0 : "nan" }
            { for (j = 2; j <= NF; j++) { e = index($j, "="); if (e > 1) v[substr($j, 1, e - 1)] = substr($j, e + 1) }
              print i, "osc", t0 + tin, tin, num(v["gp"]), num(v["gp_err"]), "nan", "nan", num(v["gpp"]), num(v["gpp_err"]) }' \
            >> "$TSV.tmp"
    done
    T0=$(awk -v a="$T0" -v p="$period" -v c="$PCYC" -v n="$np" 'BEGIN { printf "%.10g", a + n * c * p }')
}

if [ "$MODE" = rot ]; then rot_interval 1 "$LOW" "$T1"; else osc_interval 1 "$T1"; fi
say "interval 1 done: $(awk -F'\t' 'END { printf "%s = %.4g +- %.2g", ($2 == "rot" ? "eta" : "G'"'"'"), $5, $6 }' "$TSV.tmp")"
rot_interval 2 "$HIGH" "$T2"
say "interval 2 done: $(awk -F'\t' 'END { printf "eta = %.4g +- %.2g", $5, $6 }' "$TSV.tmp")"
if [ "$MODE" = rot ]; then rot_interval 3 "$LOW" "$T3"; else osc_interval 3 "$T3"; fi
mv "$TSV.tmp" "$TSV"

# The analysis, from the table alone.
awk -F'\t' -v nref="$REF_POINTS" -v at="$AT" -v low="$LOW" -v mode="$MODE" '
    function num(s) { return s ~ /^[-+]?[0-9.]/ }
    NR == 1 { next }
    $1 == 1 { n1++; v1[n1] = $5; e1[n1] = num($6) ? $6 : 0 }
    $1 == 2 { n2++; s2 += $5; q2 += (num($6) ? $6 : 0) ^ 2; if (num($7) && $7 + 0 > smax) smax = $7 + 0 }
    $1 == 3 { n3++; t3[n3] = $4; v3[n3] = $5; e3[n3] = num($6) ? $6 : 0 }
    END {
        k = nref < n1 ? nref : n1
        for (i = n1 - k + 1; i <= n1; i++) { m += v1[i]; q += e1[i] ^ 2 }
        m /= k; pe = sqrt(q) / k
        for (i = n1 - k + 1; i <= n1; i++) ss += (v1[i] - m) ^ 2
        se = k > 1 ? sqrt(ss / (k - 1) / k) : 0
        re = pe > se ? pe : se
        sd = k > 1 ? sqrt(ss / (k - 1)) : 0
        printf "ref=%.6g\nref_err=%.3g\nref_points=%d\nref_scatter=%.3g\n", m, re, k, sd
        printf "high=%.6g\nhigh_err=%.3g\n", s2 / n2, sqrt(q2) / n2
        if (mode == "rot") printf "stress_bound=%.4g\n", 100 * smax / (m * low)
        # the width of a point of interval 3: twice its middle
        w = 2 * t3[1]
        nt = split(at, T, " ")
        for (j = 1; j <= nt; j++) {
            p = int(T[j] / w - 1e-9) + 1; if (p < 1) p = 1; if (p > n3) p = n3
            r = 100 * v3[p] / m
            ep = e3[p] > sd ? e3[p] : sd
            rerr = (v3[p] != 0 && m != 0) ? (r < 0 ? -r : r) * sqrt((ep / v3[p]) ^ 2 + (re / m) ^ 2) : "nan"
            printf "recovery_%s=%.4g\nrecovery_%s_err=%.2g\nt_recovery_%s=%.6g\n", T[j], r, T[j], rerr, T[j], t3[p]
        }
    }' "$TSV" > "$TXT.tmp"
mv "$TXT.tmp" "$TXT"
say "$(tr '\n' ' ' < "$TXT")"

REF=$(awk -F= '$1 == "ref" { print $2 }' "$TXT")
B1=$(awk -F'\t' '$1 == 2 { print $3 - $4; exit }' "$TSV")
B2=$(awk -F'\t' '$1 == 3 { print $3 - $4; exit }' "$TSV")
YL=$([ "$MODE" = rot ] && echo "viscosity {/Symbol h}" || echo "G', G''")
# a label at each recovery point: "R = x%"
LABELS=$(awk -F= -v b2="$B2" -v ref="$REF" '
    $1 ~ /^recovery_[^_]*$/ { r[substr($1, 10)] = $2 }
    $1 ~ /^t_recovery_/ { t[substr($1, 12)] = $2 }
    END { for (k in r) printf "set label \"%s%%\" at first %.10g, first %.10g offset 0,1.2 center tc rgb \"#2ca02c\"\n", r[k], b2 + t[k], ref * r[k] / 100 }' "$TXT")
GP=$OUT/thixotropy-3itt.gp
{
    cat << EOF
# 3ITT of $TSV (phi=$PHI, N=$N, mode=$MODE): gnuplot $GP
$(png_terminal 900 500)
set output '$OUT/thixotropy-3itt.png'
set datafile separator tab
set title '3ITT ($MODE), {/Symbol f} = $PHI, N = $N'
set logscale y
set format y '10^{%T}'
set xlabel 'time t'
set ylabel "$YL"
set key top right
set object 1 rect from first $B1, graph 0 to first $B2, graph 1 fc rgb '#eeeeee' fillstyle solid 1.0 noborder behind
set arrow from graph 0, first $REF to graph 1, first $REF nohead dt 2 lc rgb '#7f7f7f'
$LABELS
EOF
    if [ "$MODE" = rot ]; then
        cat << EOF
plot '$TSV' skip 1 using 3:5:6 with yerrorlines pt 7 lc rgb '#1f77b4' title '{/Symbol h}(t)'
EOF
    else
        cat << EOF
set y2label 'viscosity {/Symbol h} (interval 2)'
set y2tics
set logscale y2
set format y2 '10^{%T}'
set ytics nomirror
plot '$TSV' skip 1 using 3:(strcol(2) eq "osc" ? \$5 : 1/0):6 with yerrorbars pt 7 lc rgb '#1f77b4' title "G'", \\
     '' skip 1 using 3:(strcol(2) eq "osc" ? \$9 : 1/0):10 with yerrorbars pt 5 lc rgb '#d62728' title "G''", \\
     '' skip 1 using 3:(strcol(2) eq "rot" ? \$5 : 1/0):6 axes x1y2 with yerrorbars pt 6 lc rgb '#ff7f0e' title '{/Symbol h} (interval 2)'
EOF
    fi
} > "$GP"
plot_png "$GP" "$OUT/thixotropy-3itt.png"
say "wrote $TSV, $TXT$([ -f "$OUT/thixotropy-3itt.png" ] && echo " and $OUT/thixotropy-3itt.png")"
