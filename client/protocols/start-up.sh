#!/usr/bin/env bash
# start-up.sh: start-up of shear - a constant rate from rest - with the stress overshoot
# (the peak stress and the strain at the peak) and the steady stress it settles to.
# Units: rheod's (docs/model.md: length d, stress k_n, time sqrt(rho d^2 / k_n)).
#
# usage: start-up.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                    [--rate 1e-3] [--strain 2] [--rest-time 0] [--steady-from 0.5]
#                    [--smooth 0.02] [--every 10] [--param KEY=VALUE]... [--no-prepare]
#                    [--out DIR]
#
# A new sample (unless --no-prepare) at rest (set-rate 0; with --rest-time T it first
# rests for T: `run time=T` at rate 0), then set-rate RATE; run strain=STRAIN, recorded
# with `follow control every=EVERY`.  RATE may be negative (shear the other way).
#
# Analysis (gamma: the strain since the start):
#   the stress smoothed over a strain window SMOOTH (a running mean)
#   peak_stress         sigma_max: the largest smoothed stress (in the direction of RATE)
#   strain_at_peak      gamma_max, and its spread: the strains where the smoothed stress is
#                       within one noise level of the peak
#   time_at_peak        t_max = gamma_max / |RATE|
#   steady_stress       sigma_ss: mean over gamma >= STEADY_FROM x STRAIN (error from 8
#                       blocks)
#   steady_viscosity    eta = sigma_ss / RATE
#   overshoot           sigma_max - sigma_ss, overshoot_ratio sigma_max / sigma_ss
#   stress_overshoot    yes when the overshoot exceeds 3 noise levels (the scatter of the
#                       smoothed stress in the steady window; the largest of a noisy
#                       series lies ~2 of them above its mean), else no
# The peak's error is that noise level.
#
# Output in DIR (default start-up-phiPHI):
#   start-up.tsv        the control records
#   stress-strain.tsv   gamma t sxy sxy_smooth
#   results.tsv         quantity symbol value error unit note
#   start-up.gp, start-up.png   sigma(gamma): raw, smoothed, the peak and the steady band
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
RATE=1e-3
STRAIN=2
REST=0
STEADY_FROM=0.5
SMOOTH=0.02
EVERY=10
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "${SAMPLE_OPTIONS[@]}"
    "--rate        RATE"
    "--strain      STRAIN"
    "--rest-time   REST"
    "--steady-from STEADY_FROM"
    "--smooth      SMOOTH"
    "--every       EVERY"
)
parse_options "$@"
need_nonzero --rate "$RATE"
awk -v r="$RATE" 'BEGIN { exit !(r <= 10 && r >= -10) }' || die "--rate must lie in [-10, 10]"
need_positive --strain "$STRAIN"
need_nonneg --rest-time "$REST"
need_positive --smooth "$SMOOTH"
need_count --every "$EVERY"
need_real --steady-from "$STEADY_FROM"
awk -v f="$STEADY_FROM" 'BEGIN { exit !(f > 0 && f < 1) }' || die "--steady-from must lie in (0, 1)"
OUT=${OUT:-start-up-phi$PHI}
mkdir -p "$OUT"
connect
setup_sample
ctl set-rate 0 > /dev/null
if awk -v r="$REST" 'BEGIN { exit !(r > 0) }'; then run_wait time="$REST"; fi
say "phi=$PHI n=$N: start-up at rate $RATE to strain $STRAIN -> $OUT"
ctl set-rate "$RATE" > /dev/null
follow_prog control "$EVERY" "$OUT/start-up.tsv" run strain="$STRAIN"
ctl set-rate 0 > /dev/null

# gamma (in the direction of the rate: |strain since the start|), the stress signed by the
# rate's direction, and its running mean over SMOOTH
awk -F'\t' -v OFS='\t' -v OFMT=%.12g -v w="$SMOOTH" -v r="$RATE" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { if ($c["ptime"] != "nan" && start == "") { start = $c["strain"] - $c["pstrain"]; t0 = $c["time"] - $c["ptime"] }
      if (start == "") next
      d = r < 0 ? -1 : 1; G[n] = d * ($c["strain"] - start); T[n] = $c["time"] - t0; S[n] = d * $c["sxy"]; n++ }
    END {
        print "gamma", "t", "sxy", "sxy_smooth"
        lo = 0; sum = 0; hi = 0
        for (i = 0; i < n; i++) {
            while (hi < n && G[hi] <= G[i] + w / 2) sum += S[hi++]
            while (G[lo] < G[i] - w / 2) sum -= S[lo++]
            print G[i], T[i], S[i], sum / (hi - lo)
        }
    }' "$OUT/start-up.tsv" > "$OUT/stress-strain.tsv.part"
mv "$OUT/stress-strain.tsv.part" "$OUT/stress-strain.tsv"
SS=$OUT/stress-strain.tsv
g_ss=$(awk -v f="$STEADY_FROM" -v s="$STRAIN" 'BEGIN { printf "%.10g", f * s }')
read -r sss sss_err nss <<< "$(block_mean "$SS" sxy gamma "$g_ss" "$STRAIN")"
[ "${nss:-0}" -ge 16 ] || die "too few records in the steady window ($nss): a smaller --every or --steady-from"

awk -F'\t' -v OFS='\t' -v ss="$sss" -v sse="$sss_err" -v gss="$g_ss" -v rate="$RATE" \
    -v w="$SMOOTH" "$RESULTS_AWK"'
    NR == 1 { next }
    { g[n] = $1; sm[n] = $4; n++
      if ($1 >= gss) { k++; a += $4; q += $4 * $4 }
      if (pk == "" || $4 > pk) { pk = $4; ip = n - 1 } }
    END {
        results_header()
        m = a / k; v = (q - k * m * m) / (k - 1); noise = sqrt(v > 0 ? v : 0)
        lo = hi = ip
        while (lo > 0 && sm[lo - 1] >= pk - noise) lo--
        while (hi < n - 1 && sm[hi + 1] >= pk - noise) hi++
        ar = rate < 0 ? -rate : rate
        row("peak_stress", "sigma_max", pk, noise, "k_n", sprintf("largest stress smoothed over a strain of %g", w))
        row("strain_at_peak", "gamma_max", g[ip], 0.5 * (g[hi] - g[lo]), "1", "error: half the strain range within one noise level of the peak")
        row("time_at_peak", "t_max", g[ip] / ar, 0.5 * (g[hi] - g[lo]) / ar, "time", "gamma_max / |rate|")
        row("steady_stress", "sigma_ss", ss, sse, "k_n", sprintf("mean stress over gamma >= %g", gss))
        row("steady_viscosity", "eta", ss / ar, num(sse) ? sse / ar : "nan", "k_n time", sprintf("sigma_ss / |rate|, rate %g", rate))
        row("overshoot", "sigma_max - sigma_ss", pk - ss, num(sse) ? sqrt(noise * noise + sse * sse) : noise, "k_n", "")
        if (ss != 0) row("overshoot_ratio", "sigma_max/sigma_ss", pk / ss, num(sse) ? (pk / ss) * sqrt((noise / pk)^2 + (sse / ss)^2) : "nan", "1", "")
        row("stress_overshoot", "", pk - ss > 3 * noise ? "yes" : "no", "-", "", sprintf("overshoot beyond 3 noise levels (noise %.3g: scatter of the smoothed stress for gamma >= %g)", noise, gss))
    }' "$SS" > "$OUT/results.tsv.part"
mv "$OUT/results.tsv.part" "$OUT/results.tsv"

val() { awk -F'\t' -v q="$1" -v c="${2:-3}" '$1 == q { print $c }' "$OUT/results.tsv"; }
GP=$OUT/start-up.gp
cat > "$GP" << EOF
# Start-up of shear (phi=$PHI, N=$N, rate=$RATE): gnuplot $GP
$(png_terminal 900 600)
set output '$OUT/start-up.png'
set datafile separator tab
set title 'rheod start-up of shear, {/Symbol f} = $PHI, N = $N, {/Symbol g}dot = $RATE'
set xlabel 'strain {/Symbol g}'
set ylabel 'shear stress {/Symbol s}'
set key bottom right
set samples 500
set xrange [0:$STRAIN]
ss = $sss; se = $(val steady_stress 4 | sed 's/^nan$/0/')
plot '$SS' skip 1 using 1:3 with lines lc rgb '#c7c7c7' title '{/Symbol s}', \\
     '' skip 1 using 1:4 with lines lw 2 lc rgb '#1f77b4' title 'smoothed over $SMOOTH', \\
     (x >= $g_ss ? ss : 1/0) with lines lw 2 lc rgb '#2ca02c' title '{/Symbol s}_{ss}', \\
     (x >= $g_ss ? ss + 3 * se : 1/0) with lines dt 2 lc rgb '#2ca02c' title '{/Symbol \\261}3 errors', \\
     (x >= $g_ss ? ss - 3 * se : 1/0) with lines dt 2 lc rgb '#2ca02c' notitle, \\
     '-' using 1:2:3 with yerrorbars pt 7 ps 1.5 lc rgb '#d62728' title 'peak'
$(printf '%s\t%s\t%s' "$(val strain_at_peak)" "$(val peak_stress)" "$(val peak_stress 4)")
e
EOF
plot_to "$GP" "$OUT/start-up.png"
show_results "$OUT/results.tsv"
say "wrote $OUT/results.tsv, $OUT/stress-strain.tsv$([ -f "$OUT/start-up.png" ] && echo " and $OUT/start-up.png")"
