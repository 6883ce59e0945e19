#!/usr/bin/env bash
# frequency-sweep.sh: the frequency sweep of rheod's sample: G'(omega), G''(omega), tan delta
# and |eta*| at a fixed strain amplitude (inside the linear viscoelastic range), and the
# crossover G' = G'' if there is one.
#
# usage: frequency-sweep.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.85] [--n 400]
#                           [--amplitude 1e-3] [--from 0.5] [--to 0.005] [--per-decade 3]
#                           [--cycles 4] [--skip 1] [--param KEY=VALUE]... [--no-prepare]
#                           [--out DIR]
#
# A new sample (set-n, set-param, set-phi, prepare; --no-prepare keeps the daemon's), then
# for each angular frequency omega from --from to --to (log-spaced, --per-decade points a
# decade, both ends included; from high to low, as rheometers do), on the same sample:
#   oscillate amplitude=GAMMA0 freq=OMEGA cycles=K skip=S; wait; get-moduli
# omega is in rad per time unit (simulation units: time sqrt(rho d^2/k_n), stress k_n;
# docs/model.md); the daemon rounds it to a whole number of steps per cycle and the table
# has the frequency used.  The highest frequency is limited by the time step: a cycle needs
# at least 16 steps, omega <= 2 pi/(16 dt) (pi/dt is the Nyquist frequency of the sampled
# stress); the script says so before it starts.  The strain amplitude must lie inside the
# linear range (amplitude-sweep.sh finds it): a note says when I3/I1 exceeds 0.05 anywhere.
#
# Analysis (frequency-sweep.txt, key=value lines):
#   crossovers                   how many times G' - G'' changes sign over the sweep
#   omega_c, omega_c_err, g_c    the first crossover (from low frequency up), interpolated
#                                log-log, and the modulus there; `none` without one
#   tau_c                        1/omega_c, the longest relaxation time the crossover gives
#   slope_gp, slope_gp_err       d ln G'/d ln omega and d ln G''/d ln omega over the sweep
#   slope_gpp, slope_gpp_err     (least squares, every point weighted alike; a Maxwell
#                                fluid has 2 and 1 at low omega, a solid 0 for G'; a
#                                viscous liquid 1 for G'')
#   eta_prime_low                G''/omega at the lowest frequency: the dynamic viscosity
#                                eta' (-> eta_0 of a liquid as omega -> 0), with its error
#   i3_max                       the largest I3/I1 of the sweep
# Errors: G' and G'' carry get-moduli's errors, the scatter of the analysed cycles over
# sqrt(cycles) (cycle to cycle); tan delta and |eta*| propagate them as independent.  A
# slope's error is the larger of the points' errors propagated through the fit and the
# scatter of the points about the line (more than two points).
#
# Output in DIR (default frequency-sweep-phiPHI):
#   frequency-sweep.tsv   gamma0 omega Gp Gp_err Gpp Gpp_err tan_delta tan_delta_err
#                         eta_star eta_star_err G_star sigma0 I3_I1 I5_I1 cycles
#                         (rows in the order measured, high omega first)
#   frequency-sweep.log   every get-moduli reply as received
#   frequency-sweep.txt   the analysis above
#   frequency-sweep.gp, frequency-sweep.png   G', G'' against omega (log-log, error bars,
#                         the crossover marked); tan delta and |eta*|
#                         (no PNG when no row has G' > 0 and G'' > 0: nothing on log axes)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.85
N=400
AMP=1e-3
FROM=0.5
TO=0.005
PER_DECADE=3
CYCLES=4
SKIP=1
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi        PHI"
    "--n          N"
    "--amplitude  AMP"
    "--from       FROM"
    "--to         TO"
    "--per-decade PER_DECADE"
    "--cycles     CYCLES"
    "--skip       SKIP"
    "--param      PARAMS+"
    "--out        OUT"
    "--no-prepare PREPARE=0"
)
parse_options "$@"
need_number --phi "$PHI"
need_number --n "$N" int
need_number --amplitude "$AMP"
need_number --from "$FROM"
need_number --to "$TO"
need_number --per-decade "$PER_DECADE" int
need_number --cycles "$CYCLES" int
need_number --skip "$SKIP" count
[ "$((CYCLES - SKIP))" -ge 2 ] || die "--cycles minus --skip must be at least 2 (error bars)"
OUT=${OUT:-frequency-sweep-phi$PHI}
FREQS=$(log_points "$FROM" "$TO" "$PER_DECADE" | sort -g -r)

connect
for w in $FREQS; do check_osc "$AMP" "$w"; done
setup_sample
mkdir -p "$OUT"
TSV=$OUT/frequency-sweep.tsv
LOG=$OUT/frequency-sweep.log
TXT=$OUT/frequency-sweep.txt
say "phi=$PHI n=$N gamma0=$AMP, omega from $FROM to $TO ($(words "$FREQS" | wc -l) points) -> $OUT"

points=()
for w in $FREQS; do points+=("$AMP:$w"); done
osc_sweep "$TSV" "$LOG" "$CYCLES" "$SKIP" \
    '{ printf "omega=%.4g G'"'"'=%.4g +- %.2g  G'"''"'=%.4g +- %.2g  tan d=%.3g", $2, $3, $4, $5, $6, $7 }' \
    "${points[@]}"

# The analysis, from the table alone.  Crossings are looked for from low omega up.
SORTED=$OUT/.frequency-sweep.up.tsv
{ head -n 1 "$TSV"; tail -n +2 "$TSV" | sort -t "$(printf '\t')" -k2,2g; } > "$SORTED"
{
    ncross=$(crossings "$SORTED" 2 3 4 5 6 | wc -l)
    echo "crossovers=$ncross"
    if [ "$ncross" -gt 0 ]; then
        read -r -a cross_f < <(crossings "$SORTED" 2 3 4 5 6 | head -n 1)
        set -- "${cross_f[@]}"
        printf 'omega_c=%s\nomega_c_err=%s\ng_c=%s\n' "$1" "$2" "$3"
        awk -v w="$1" 'BEGIN { printf "tau_c=%.6g\n", 1 / w }'
    else
        echo "omega_c=none"
    fi
    # least squares of ln G against ln omega (rows with G > 0), every point weighted alike
    for col in 3 5; do
        name=$([ $col = 3 ] && echo slope_gp || echo slope_gpp)
        awk -F'\t' -v c="$col" -v name="$name" '
            function e(s) { return s ~ /^[-+]?[0-9.]/ ? s + 0 : 0 }
            NR == 1 || !($c ~ /^[+]?[0-9.]/ && $c + 0 > 0) { next }
            { n++; x[n] = log($2); y[n] = log($c); s[n] = e($(c + 1)) / $c; mx += x[n]; my += y[n] }
            END {
                if (n < 2) { printf "%s=none\n", name; exit }
                mx /= n; my /= n
                for (i = 1; i <= n; i++) { Sxx += (x[i] - mx) ^ 2; Sxy += (x[i] - mx) * (y[i] - my) }
                b = Sxy / Sxx
                for (i = 1; i <= n; i++) { ssr += (y[i] - my - b * (x[i] - mx)) ^ 2; q += ((x[i] - mx) * s[i]) ^ 2 }
                ep = sqrt(q) / Sxx
                er = n > 2 ? sqrt(ssr / (n - 2) / Sxx) : 0
                printf "%s=%.4g\n%s_err=%.2g\n", name, b, name, (ep > er ? ep : er)
            }' "$SORTED"
    done
    awk -F'\t' 'NR == 2 {
            printf "eta_prime_low=%.6g\neta_prime_low_err=%s\nomega_low=%.6g\n", $5 / $2, ($6 ~ /^[0-9.]/) ? sprintf("%.3g", $6 / $2) : "nan", $2 }' "$SORTED"
    awk -F'\t' 'NR > 1 && $13 ~ /^[0-9.]/ && $13 + 0 > m { m = $13 + 0 } END { printf "i3_max=%.4g\n", m }' "$SORTED"
} > "$TXT.tmp"
mv "$TXT.tmp" "$TXT"
rm -f "$SORTED"
awk -F= '$1 == "i3_max" && $2 + 0 > 0.05 { exit 1 }' "$TXT" ||
    say "note: I3/I1 = $(awk -F= '$1 == "i3_max" { print $2 }' "$TXT") > 0.05 somewhere: gamma0=$AMP may be outside the linear range (amplitude-sweep.sh)"
say "$(tr '\n' ' ' < "$TXT")"

WC=$(awk -F= '$1 == "omega_c" { print $2 }' "$TXT")
marks=
[ "$WC" = none ] || marks="set arrow from $WC, graph 0 to $WC, graph 1 nohead dt 3 lc rgb '#9467bd'
set label 'crossover' at $WC, graph 0.05 offset 0.5,0 tc rgb '#9467bd'"
GP=$OUT/frequency-sweep.gp
cat > "$GP" << EOF
# Frequency sweep of $TSV (phi=$PHI, N=$N, gamma0=$AMP): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/frequency-sweep.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod frequency sweep, {/Symbol f} = $PHI, N = $N, {/Symbol g}_0 = $AMP'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key bottom right
set xlabel 'angular frequency {/Symbol w}'
set ylabel "G', G''"
$marks
plot '$TSV' skip 1 using 2:3:4 with yerrorlines pt 7 lc rgb '#1f77b4' title "G'", \\
     '' skip 1 using 2:5:6 with yerrorlines pt 5 lc rgb '#d62728' title "G''"
unset arrow
unset label
set ylabel 'tan {/Symbol d}'
set y2label '|{/Symbol h}*|'
set y2tics
set logscale y2
set format y2 '10^{%T}'
set ytics nomirror
set key top right
plot '$TSV' skip 1 using 2:7:8 with yerrorlines pt 7 lc rgb '#2ca02c' title 'tan {/Symbol d}', \\
     '' skip 1 using 2:9:10 axes x1y2 with yerrorlines pt 6 lc rgb '#ff7f0e' title '|{/Symbol h}*|'
unset multiplot
EOF
if has_positive_moduli "$TSV"; then
    plot_png "$GP" "$OUT/frequency-sweep.png"
else
    rm -f "$OUT/frequency-sweep.png"
    say "no row with G' > 0 and G'' > 0: nothing to plot on log axes (no PNG)"
fi
say "wrote $TSV, $TXT$([ -f "$OUT/frequency-sweep.png" ] && echo " and $OUT/frequency-sweep.png")"
