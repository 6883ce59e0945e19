#!/usr/bin/env bash
# creep-recovery.sh: creep and recovery - a stress sigma0 held for a time, then zero
# stress - with the compliance J(t), the zero-shear viscosity, the steady-state compliance
# and the recovered (elastic) strain.  Units: rheod's (docs/model.md: length d, stress k_n,
# time sqrt(rho d^2 / k_n)).
#
# usage: creep-recovery.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                          [--stress 2e-3] [--creep-time 1000] [--recovery-time 1000]
#                          [--fit-from 0.5] [--every 50] [--tau T] [--gamma G] [--max R]
#                          [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#
# A new sample (unless --no-prepare) at rest (set-rate 0), then two intervals, each
# recorded with `follow control every=EVERY`:
#   1. creep:    set-stress SIGMA0 time=CREEP_TIME   (the motor holds sigma0; the stress
#                is not a step: the motor needs a few tau to reach it, and overshoots a
#                solid before straining it back, docs/model.md "Reversal")
#   2. recovery: set-stress 0 time=RECOVERY_TIME     (zero stress: an elastic sample
#                recoils, the motor turning backwards; a liquid stops)
# SIGMA0 may be negative (creep the other way: J is still gamma/sigma0 > 0).
#
# Analysis (t from the start of the creep, gamma the strain since then):
#   J(t) = gamma(t) / sigma0                      compliance
#   a line J = J_e0 + t / eta_0 fitted over the last (1 - FIT_FROM) of the creep gives
#   zero_shear_viscosity     eta_0 = 1 / slope; n/a when the slope is within 3 errors of
#                            0 (no steady flow: a solid)
#   steady_state_compliance  J_e0 = the intercept; for a solid the mean plateau J
#   creep_slope              the slope dJ/dt
#   stress_held              the mean stress over the fit window (how well the motor
#                            held sigma0)
#   max_strain               gamma_max: the strain at the end of the creep
#   permanent_strain         gamma_inf: the mean strain over the last fifth of the
#                            recovery (the viscous part)
#   recovered_strain         gamma_r = gamma_max - gamma_inf (the elastic part)
#   recovery_percent         100 gamma_r / gamma_max
#   recoverable_compliance   J_r = gamma_r / sigma0
#   recovery_rate            the strain rate over the last fifth of the recovery (not 0:
#                            still recovering, gamma_inf is a bound)
# Errors: from the scatter of 4 (fit) or 8 (means) consecutive blocks of the window, the
# records being correlated; "-" where the quantity is one reading, not a statistic.
#
# Output in DIR (default creep-recovery-phiPHI):
#   creep.tsv, recovery.tsv   the control records (step time strain gdot sxy target sxy_f
#                             pstrain ptime motor)
#   compliance.tsv            t gamma J sxy gdot interval (creep|recovery)
#   results.tsv               quantity symbol value error unit note
#   creep-recovery.gp, creep-recovery.png   J(t) with the fit; the stress against time
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
SIGMA0=2e-3
CREEP=1000
RECOVERY=1000
FIT_FROM=0.5
EVERY=50
MOTOR=()
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "${SAMPLE_OPTIONS[@]}"
    "--stress        SIGMA0"
    "--creep-time    CREEP"
    "--recovery-time RECOVERY"
    "--fit-from      FIT_FROM"
    "--every         EVERY"
    "--tau           MOTOR+tau="
    "--gamma         MOTOR+gamma="
    "--max           MOTOR+max="
)
parse_options "$@"
need_nonzero --stress "$SIGMA0"
need_positive --creep-time "$CREEP"
need_positive --recovery-time "$RECOVERY"
need_count --every "$EVERY"
need_real --fit-from "$FIT_FROM"
awk -v f="$FIT_FROM" 'BEGIN { exit !(f >= 0 && f < 1) }' || die "--fit-from must lie in [0, 1)"
OUT=${OUT:-creep-recovery-phi$PHI}
mkdir -p "$OUT"
connect
setup_sample
ctl set-rate 0 > /dev/null
say "phi=$PHI n=$N: creep at sigma0=$SIGMA0 for $CREEP, recovery for $RECOVERY -> $OUT"

follow_prog control "$EVERY" "$OUT/creep.tsv" set-stress "$SIGMA0" time="$CREEP" ${MOTOR[@]+"${MOTOR[@]}"}
follow_prog control "$EVERY" "$OUT/recovery.tsv" set-stress 0 time="$RECOVERY"

# compliance.tsv: both intervals on one clock and one strain origin
awk -F'\t' -v OFS='\t' -v OFMT=%.12g -v s0="$SIGMA0" -v tc="$CREEP" '
    FNR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; part++; next }
    $c["motor"] == "none" || $c["ptime"] == "nan" { next }
    {
        t = $c["ptime"] + 0; g = $c["pstrain"] + 0
        if (part == 1) gmax = g; else { t += tc; g += gmax }
        print t, g, g / s0, $c["sxy"], $c["gdot"], part == 1 ? "creep" : "recovery"
    }
    BEGIN { print "t", "gamma", "J", "sxy", "gdot", "interval" }' \
    "$OUT/creep.tsv" "$OUT/recovery.tsv" > "$OUT/compliance.tsv.part"
mv "$OUT/compliance.tsv.part" "$OUT/compliance.tsv"
C=$OUT/compliance.tsv

t_fit=$(awk -v a="$FIT_FROM" -v t="$CREEP" 'BEGIN { printf "%.10g", a * t }')
t_rec=$(awk -v tc="$CREEP" -v tr="$RECOVERY" 'BEGIN { printf "%.10g", tc + 0.8 * tr }')
t_end=$(awk -v tc="$CREEP" -v tr="$RECOVERY" 'BEGIN { printf "%.10g", tc + tr }')
read -r a a_err b b_err nfit <<< "$(fit_line "$C" t J "$t_fit" "$CREEP")"
read -r jm jm_err _ <<< "$(block_mean "$C" J t "$t_fit" "$CREEP")"
read -r sh sh_err _ <<< "$(block_mean "$C" sxy t "$t_fit" "$CREEP")"
read -r ginf ginf_err _ <<< "$(block_mean "$C" gamma t "$t_rec" "$t_end")"
read -r _ _ rr rr_err _ <<< "$(fit_line "$C" t gamma "$t_rec" "$t_end")"
gmax=$(awk -F'\t' '$6 == "creep" { g = $2 } END { print g }' "$C")
[ "${nfit:-0}" -ge 8 ] || die "too few records in the fit window ($nfit): more --creep-time or a smaller --every"

awk -v OFS='\t' -v s0="$SIGMA0" -v a="$a" -v ae="$a_err" -v b="$b" -v be="$b_err" \
    -v jm="$jm" -v jme="$jm_err" -v sh="$sh" -v she="$sh_err" -v gmax="$gmax" \
    -v ginf="$ginf" -v gie="$ginf_err" -v rr="$rr" -v rre="$rr_err" -v tf="$t_fit" -v tc="$CREEP" \
    "$RESULTS_AWK"'
    BEGIN {
        results_header()
        win = sprintf("fit of J(t) over t in [%g, %g]", tf, tc)
        flows = num(b) && num(be) && b > 3 * be
        if (flows) {
            row("zero_shear_viscosity", "eta_0", 1 / b, num(be) ? be / (b * b) : "nan", "k_n sqrt(rho d^2/k_n)", "1/slope, " win)
            row("steady_state_compliance", "J_e0", a, ae, "1/k_n", "intercept, " win)
        } else {
            row("zero_shear_viscosity", "eta_0", "n/a", "-", "k_n sqrt(rho d^2/k_n)",
                sprintf("no steady flow: slope %.3g +- %.2g of J(t) within 3 errors of 0 (a solid)", b, be))
            row("steady_state_compliance", "J_e0", jm, jme, "1/k_n", "the plateau: mean J, " win)
        }
        row("creep_slope", "dJ/dt", b, be, "1/(k_n time)", win)
        row("stress_held", "sigma", sh, she, "k_n", sprintf("mean stress over the fit window (target %g)", s0))
        row("max_strain", "gamma_max", gmax, "-", "1", "strain at the end of the creep")
        row("permanent_strain", "gamma_inf", ginf, gie, "1", "mean strain over the last fifth of the recovery")
        gr = gmax - ginf
        row("recovered_strain", "gamma_r", gr, gie, "1", "gamma_max - gamma_inf: the elastic, recoverable part")
        if (gmax != 0) {
            row("recovery_percent", "R", 100 * gr / gmax, num(gie) ? 100 * gie / (gmax < 0 ? -gmax : gmax) : "nan", "%", "100 gamma_r / gamma_max")
        } else row("recovery_percent", "R", "n/a", "-", "%", "no creep strain")
        row("recoverable_compliance", "J_r", gr / s0, num(gie) ? gie / (s0 < 0 ? -s0 : s0) : "nan", "1/k_n", "gamma_r / sigma0")
        row("recovery_rate", "dgamma/dt", rr, rre, "1/time", "over the last fifth of the recovery: 0 when recovered")
    }' > "$OUT/results.tsv.part"
mv "$OUT/results.tsv.part" "$OUT/results.tsv"

fit_plot=
if awk -v b="$b" 'BEGIN { exit !(b == b + 0) }'; then
    fit_plot=", (x >= $t_fit && x <= $CREEP ? $a + $b * x : 1/0) lw 2 dt 2 lc rgb '#d62728' title 'fit J_{e0} + t/{/Symbol h}_0'"
fi
GP=$OUT/creep-recovery.gp
cat > "$GP" << EOF
# Creep and recovery (phi=$PHI, N=$N, sigma0=$SIGMA0): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/creep-recovery.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod creep and recovery, {/Symbol f} = $PHI, N = $N, {/Symbol s}_0 = $SIGMA0'
set xlabel 'time t'
set ylabel 'compliance J = {/Symbol g}/{/Symbol s}_0'
set key top right
set samples 400
set arrow from $CREEP, graph 0 to $CREEP, graph 1 nohead dt 3 lc rgb '#888888'
plot '$C' skip 1 using 1:(strcol(6) eq "creep" ? \$3 : 1/0) with lines lw 2 lc rgb '#1f77b4' title 'creep', \\
     '' skip 1 using 1:(strcol(6) eq "recovery" ? \$3 : 1/0) with lines lw 2 lc rgb '#2ca02c' title 'recovery'$fit_plot
set ylabel 'shear stress {/Symbol s}'
plot '$C' skip 1 using 1:4 with lines lc rgb '#9467bd' title '{/Symbol s}(t)', \\
     (x <= $CREEP ? $SIGMA0 : 0) with lines dt 2 lc rgb '#000000' title 'target'
unset multiplot
EOF
plot_to "$GP" "$OUT/creep-recovery.png"
show_results "$OUT/results.tsv"
say "wrote $OUT/results.tsv, $OUT/compliance.tsv$([ -f "$OUT/creep-recovery.png" ] && echo " and $OUT/creep-recovery.png")"
