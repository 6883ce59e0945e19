#!/usr/bin/env bash
# step-strain.sh: stress relaxation after a step of strain - the relaxation modulus G(t)
# on a log time axis, and the residual stress a yield-stress sample keeps.  Units: rheod's
# (docs/model.md: length d, stress k_n, time sqrt(rho d^2 / k_n)).
#
# usage: step-strain.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                       [--strain 0.01] [--step-time 1] [--relax-time 1000]
#                       [--per-decade 10] [--every 10] [--param KEY=VALUE]...
#                       [--no-prepare] [--out DIR]
#
# A new sample (unless --no-prepare) at rest, then:
#   1. the step:  set-rate GAMMA0/STEP_TIME; run time=STEP_TIME  (the stated rate; the
#                 particles are put on the affine flow at once, as a real step; GAMMA0 may
#                 be negative; |rate| <= 10)
#   2. rest:      set-rate 0; run time=RELAX_TIME  (recorded at every step for the first
#                 10 time units, then every EVERY steps)
# each recorded with `follow control`.
#
# Analysis (t from the end of the step, gamma0 the strain the step reached):
#   G(t) = (sigma(t) - sigma_b) / gamma0     relaxation modulus (sigma_b: the stress at
#                                            rest before the step), averaged in log bins of t
#                                            (PER_DECADE a decade; error: the scatter in the
#                                            bin / sqrt(n), a lower bound: records correlate)
#   stress_before       sigma_b (a prepared jammed sample holds a small shear stress)
#   initial_modulus     G_0 = (sigma - sigma_b) / gamma0 at the end of the step
#   residual_stress     sigma_res: the mean stress over the last fifth of the rest (error
#                       from 8 blocks); a yield-stress sample keeps one, a liquid relaxes
#                       to zero
#   equilibrium_modulus G_e = (sigma_res - sigma_b) / gamma0
#   relaxed_percent     100 (1 - G_e / G_0)
#   half_relaxation_time t_1/2: the first bin where G falls below (G_0 + G_e)/2
#   residual            yes when sigma_res exceeds 3 errors and 1% of sigma(0), else no
#
# Output in DIR (default step-strain-phiPHI):
#   before.tsv, step.tsv, rest-early.tsv, rest-late.tsv   the control records
#   relaxation.tsv      t G G_err n (log bins)
#   results.tsv         quantity symbol value error unit note
#   step-strain.gp, step-strain.png   G(t) on log t; the stress and strain of the step
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
GAMMA0=0.01
STEP_TIME=1
RELAX=1000
PER_DECADE=10
EVERY=10
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "${SAMPLE_OPTIONS[@]}"
    "--strain     GAMMA0"
    "--step-time  STEP_TIME"
    "--relax-time RELAX"
    "--per-decade PER_DECADE"
    "--every      EVERY"
)
parse_options "$@"
need_nonzero --strain "$GAMMA0"
need_positive --step-time "$STEP_TIME"
need_positive --relax-time "$RELAX"
need_count --per-decade "$PER_DECADE"
need_count --every "$EVERY"
RATE=$(awk -v g="$GAMMA0" -v t="$STEP_TIME" 'BEGIN { printf "%.12g", g / t }')
awk -v r="$RATE" 'BEGIN { exit !(r <= 10 && r >= -10) }' ||
    die "the step's rate --strain/--step-time = $RATE exceeds 10: a longer --step-time"
OUT=${OUT:-step-strain-phi$PHI}
mkdir -p "$OUT"
connect
setup_sample
ctl set-rate 0 > /dev/null
say "phi=$PHI n=$N: step of strain $GAMMA0 at rate $RATE over $STEP_TIME, rest for $RELAX -> $OUT"

follow_prog control 1 "$OUT/before.tsv" run steps=10
s_before=$(awk -F'\t' 'NR > 1 { s = $5 } END { print s }' "$OUT/before.tsv")
ctl set-rate "$RATE" > /dev/null
follow_prog control 1 "$OUT/step.tsv" run time="$STEP_TIME"
ctl set-rate 0 > /dev/null
early=$(awk -v r="$RELAX" 'BEGIN { print (r < 10 ? r : 10) }')
follow_prog control 1 "$OUT/rest-early.tsv" run time="$early"
rest=$(awk -v r="$RELAX" -v e="$early" 'BEGIN { printf "%.12g", r - e }')
if awk -v r="$rest" 'BEGIN { exit !(r > 0) }'; then
    follow_prog control "$EVERY" "$OUT/rest-late.tsv" run time="$rest"
else
    head -n 1 "$OUT/rest-early.tsv" > "$OUT/rest-late.tsv"
fi

# rest.tsv: t (since the end of the step) and sxy of both rest intervals
awk -F'\t' -v OFS='\t' -v OFMT=%.12g '
    FNR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; part++; next }
    part == 1 {
        if ($c["ptime"] != "nan" && start == "") start = $c["strain"] - $c["pstrain"]
        t0 = $c["time"]; g0 = $c["strain"] - start; s0 = $c["sxy"]; next
    }
    $c["time"] > t0 { print $c["time"] - t0, $c["sxy"], $c["strain"] }
    END { printf "%.12g\t%.12g\n", g0, s0 > "/dev/stderr" }
    BEGIN { print "t", "sxy", "strain" }' \
    "$OUT/step.tsv" "$OUT/rest-early.tsv" "$OUT/rest-late.tsv" > "$OUT/rest.tsv" 2> "$OUT/step.end"
read -r g_step s_step < "$OUT/step.end"
rm -f "$OUT/step.end"
awk -v g="$g_step" 'BEGIN { exit !(g != 0) }' || die "the step made no strain"

awk -F'\t' -v OFS='\t' -v g0="$g_step" -v k="$PER_DECADE" -v sb="$s_before" '
    NR == 1 { next }
    $1 > 0 { b = int(k * log($1) / log(10) + 1000) - 1000; n[b]++; x = $2 - sb; s[b] += x; q[b] += x * x; t[b] += log($1)
             if (!seen++) lo = hi = b; if (b < lo) lo = b; if (b > hi) hi = b }
    END {
        print "t", "G", "G_err", "n"
        for (b = lo; b <= hi; b++) {
            if (!n[b]) continue
            m = s[b] / n[b]; v = n[b] > 1 ? (q[b] - n[b] * m * m) / (n[b] - 1) : -1
            e = (v >= 0) ? sprintf("%.4g", sqrt(v / n[b]) / (g0 < 0 ? -g0 : g0)) : "nan"
            printf "%.6g\t%.8g\t%s\t%d\n", exp(t[b] / n[b]), m / g0, e, n[b]
        }
    }' "$OUT/rest.tsv" > "$OUT/relaxation.tsv.part"
mv "$OUT/relaxation.tsv.part" "$OUT/relaxation.tsv"

t_res=$(awk -v r="$RELAX" 'BEGIN { printf "%.10g", 0.8 * r }')
read -r sres sres_err _ <<< "$(block_mean "$OUT/rest.tsv" sxy t "$t_res" "$RELAX")"
awk -F'\t' -v OFS='\t' -v g0="$g_step" -v s0="$s_step" -v sr="$sres" -v se="$sres_err" -v sb="$s_before" \
    -v rate="$RATE" -v tr="$t_res" -v rel="$OUT/relaxation.tsv" "$RESULTS_AWK"'
    BEGIN {
        results_header()
        row("step_strain", "gamma_0", g0, "-", "1", sprintf("reached at rate %g", rate))
        row("stress_before", "sigma_b", sb, "-", "k_n", "the sample at rest before the step (subtracted in G)")
        s0 -= sb
        row("initial_modulus", "G_0", s0 / g0, "-", "k_n", "(stress at the end of the step - sigma_b) / gamma_0")
        row("residual_stress", "sigma_res", sr, se, "k_n", sprintf("mean stress over t >= %g", tr))
        sr -= sb
        ae = (g0 < 0 ? -g0 : g0)
        row("equilibrium_modulus", "G_e", sr / g0, num(se) ? se / ae : "nan", "k_n", "(sigma_res - sigma_b) / gamma_0")
        if (s0 != 0)
            row("relaxed_percent", "", 100 * (1 - sr / s0), num(se) ? 100 * se / (s0 < 0 ? -s0 : s0) : "nan", "%", "100 (1 - G_e / G_0)")
        half = 0.5 * (s0 / g0 + sr / g0); th = "n/a"
        while ((getline line < rel) > 0) {
            split(line, f, "\t")
            if (f[1] == "t") continue
            if ((s0 / g0 > half && f[2] <= half) || (s0 / g0 < half && f[2] >= half)) { th = f[1]; break }
        }
        row("half_relaxation_time", "t_1/2", th, "-", "time", "first log bin with G <= (G_0 + G_e)/2")
        sig = num(se) && (sr < 0 ? -sr : sr) > 3 * se && (sr < 0 ? -sr : sr) > 0.01 * (s0 < 0 ? -s0 : s0)
        row("residual", "", sig ? "yes" : "no", "-", "", "sigma_res - sigma_b beyond 3 errors and 1% of sigma(0) - sigma_b: a yield-stress sample")
    }' > "$OUT/results.tsv.part"
mv "$OUT/results.tsv.part" "$OUT/results.tsv"

GP=$OUT/step-strain.gp
cat > "$GP" << EOF
# Step strain (phi=$PHI, N=$N, gamma0=$g_step): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/step-strain.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod step strain, {/Symbol f} = $PHI, N = $N, {/Symbol g}_0 = $GAMMA0 at rate $RATE'
set logscale x
set format x '10^{%T}'
set xlabel 'time since the step t'
set ylabel 'relaxation modulus G(t) = {/Symbol s}/{/Symbol g}_0'
set key top right
plot '$OUT/relaxation.tsv' skip 1 using 1:2:(strcol(3) eq "nan" ? 0 : \$3) with yerrorbars pt 7 ps 0.8 lc rgb '#1f77b4' title 'G(t)', \\
     '' skip 1 using 1:2 with lines lc rgb '#1f77b4' notitle, \\
     ($sres - $s_before) / $g_step with lines dt 2 lc rgb '#d62728' title 'G_e'
unset logscale x
set format x '%g'
set xlabel 'time since the step began'
set ylabel 'shear stress {/Symbol s}'
set y2label 'strain {/Symbol g}'
set y2tics
plot '$OUT/step.tsv' skip 1 using 9:(strcol(9) eq "nan" ? 1/0 : \$5) with lines lc rgb '#9467bd' title '{/Symbol s}', \\
     '' skip 1 using 9:(strcol(9) eq "nan" ? 1/0 : \$8) axes x1y2 with lines dt 2 lc rgb '#000000' title '{/Symbol g}'
unset multiplot
EOF
plot_to "$GP" "$OUT/step-strain.png"
show_results "$OUT/results.tsv"
say "wrote $OUT/results.tsv, $OUT/relaxation.tsv$([ -f "$OUT/step-strain.png" ] && echo " and $OUT/step-strain.png")"
