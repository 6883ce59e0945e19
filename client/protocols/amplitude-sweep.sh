#!/usr/bin/env bash
# amplitude-sweep.sh: the amplitude sweep (strain sweep) of rheod's sample: G', G'' and
# |eta*| against the strain amplitude gamma0 at a fixed angular frequency, the end of the
# linear viscoelastic (LVE) range, the flow point G' = G'' and the third harmonic I3/I1.
#
# usage: amplitude-sweep.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.85] [--n 400]
#                           [--freq 0.05] [--from 1e-4] [--to 1] [--per-decade 4]
#                           [--cycles 4] [--skip 1] [--tolerance 5] [--plateau-points 3]
#                           [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#
# A new sample (set-n, set-param, set-phi, prepare; --no-prepare keeps the daemon's), then
# for each amplitude gamma0 from --from to --to (log-spaced, --per-decade points a decade,
# both ends included), on the same sample, the smallest first:
#   oscillate amplitude=GAMMA0 freq=OMEGA cycles=K skip=S; wait; get-moduli
# OMEGA (--freq) is the angular frequency in rad per time unit (simulation units: time
# sqrt(rho d^2/k_n), stress k_n; docs/model.md); the daemon rounds it to a whole number of
# steps per cycle and the table has the frequency used.  The first S cycles of each
# amplitude are a transient, left out; the other K - S (at least 2) are analysed.
#
# Analysis (amplitude-sweep.txt, key=value lines):
#   gp_plateau, gp_plateau_err   the LVE plateau: mean G' of the --plateau-points smallest
#                                amplitudes
#   gamma_lve, gamma_lve_err     end of the LVE range: the amplitude where G' first leaves
#                                the plateau by --tolerance percent (5 or 10 are usual),
#                                beyond the plateau points, interpolated in log gamma0
#                                between the two amplitudes around it; `none` when G'
#                                stays on its plateau (a note when the plateau points
#                                themselves scatter by more than the tolerance)
#   tau_y                        the stress amplitude there (sigma0 = gamma0 |G*|): the
#                                "yield point" of the amplitude sweep
#   gamma_f, gamma_f_err, g_f    the flow point: where G' falls below G'' (log-log
#                                interpolation), and the modulus there; `none` without one
#   tau_f                        the stress amplitude at the flow point
#   tau_f_over_tau_y             the flow transition index
#   i3_lve, i3_max               I3/I1 at the last amplitude inside the LVE range, and its
#                                largest value in the sweep
# Errors: G' and G'' carry get-moduli's errors, the scatter of the analysed cycles over
# sqrt(cycles) (cycle to cycle); |eta*| and tan delta propagate them as independent; I3/I1
# has none (get-moduli reports it over all analysed cycles together).  The errors of
# gamma_lve and gamma_f come from the errors of the two amplitudes around them; the
# spacing of the amplitudes (--per-decade) is a further limit.
#
# Output in DIR (default amplitude-sweep-phiPHI):
#   amplitude-sweep.tsv   gamma0 omega Gp Gp_err Gpp Gpp_err tan_delta tan_delta_err
#                         eta_star eta_star_err G_star sigma0 I3_I1 I5_I1 cycles
#   amplitude-sweep.log   every get-moduli reply as received
#   amplitude-sweep.txt   the analysis above
#   amplitude-sweep.gp, amplitude-sweep.png   G', G'' against gamma0 (log-log, error bars,
#                         the LVE end and the flow point marked); |eta*| and I3/I1
#                         (no PNG when no row has G' > 0 and G'' > 0: nothing on log axes)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.85
N=400
FREQ=0.05
FROM=1e-4
TO=1
PER_DECADE=4
CYCLES=4
SKIP=1
TOL=5
PLATEAU=3
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi            PHI"
    "--n              N"
    "--freq           FREQ"
    "--from           FROM"
    "--to             TO"
    "--per-decade     PER_DECADE"
    "--cycles         CYCLES"
    "--skip           SKIP"
    "--tolerance      TOL"
    "--plateau-points PLATEAU"
    "--param          PARAMS+"
    "--out            OUT"
    "--no-prepare     PREPARE=0"
)
parse_options "$@"
need_number --phi "$PHI"
need_number --n "$N" int
need_number --freq "$FREQ"
need_number --from "$FROM"
need_number --to "$TO"
need_number --per-decade "$PER_DECADE" int
need_number --cycles "$CYCLES" int
need_number --skip "$SKIP" count
need_number --tolerance "$TOL"
need_number --plateau-points "$PLATEAU" int
[ "$((CYCLES - SKIP))" -ge 2 ] || die "--cycles minus --skip must be at least 2 (error bars)"
awk -v t="$TOL" 'BEGIN { exit !(t < 100) }' || die "--tolerance is in percent, below 100"
OUT=${OUT:-amplitude-sweep-phi$PHI}
AMPS=$(log_points "$FROM" "$TO" "$PER_DECADE" | sort -g)
[ "$(words "$AMPS" | wc -l)" -gt "$PLATEAU" ] ||
    die "the sweep has no more amplitudes than --plateau-points ($PLATEAU)"

connect
for a in $AMPS; do check_osc "$a" "$FREQ"; done
setup_sample
mkdir -p "$OUT"
TSV=$OUT/amplitude-sweep.tsv
LOG=$OUT/amplitude-sweep.log
TXT=$OUT/amplitude-sweep.txt
say "phi=$PHI n=$N omega=$FREQ, gamma0 from $FROM to $TO ($(words "$AMPS" | wc -l) points) -> $OUT"

points=()
for a in $AMPS; do points+=("$a:$FREQ"); done
osc_sweep "$TSV" "$LOG" "$CYCLES" "$SKIP" \
    '{ printf "gamma0=%s G'"'"'=%.4g +- %.2g  G'"''"'=%.4g +- %.2g  I3/I1=%.3g", $1, $3, $4, $5, $6, $13 }' \
    "${points[@]}"

# The analysis, from the table alone.
{
    awk -F'\t' -v np="$PLATEAU" -v tol="$TOL" '
        function e(s) { return s ~ /^[-+]?[0-9.]/ ? s + 0 : 0 }
        NR == 1 { next }
        { n++; g[n] = $1; gp[n] = $3; gpe[n] = e($4); s0[n] = $12; i3[n] = $13 }
        END {
            for (i = 1; i <= np; i++) { m += gp[i]; v += gpe[i] ^ 2 }
            m /= np; me = sqrt(v) / np
            printf "gp_plateau=%.6g\ngp_plateau_err=%.3g\ntolerance_percent=%s\n", m, me, tol
            if (!(m > 0)) {
                printf "gamma_lve=none\nnote=no positive plateau of G%s: the sample carries no elastic stress\n", "'"'"'"
                for (i = 1; i <= n; i++) if (i3[i] ~ /^[0-9.]/ && i3[i] + 0 > i3max) i3max = i3[i] + 0
                printf "i3_max=%.6g\n", i3max
                exit
            }
            lim = tol / 100 * m
            for (i = 1; i <= n; i++) {
                if (i3[i] ~ /^[0-9.]/ && i3[i] + 0 > i3max) i3max = i3[i] + 0
                dv = gp[i] - m; off = dv > lim || dv < -lim
                if (off && i <= np) scatter = 1
                if (off && i > np && !found) found = i
            }
            if (scatter) printf "note=the plateau points scatter by more than the tolerance: more cycles or a larger sample\n"
            if (found) {
                k = found; tgt = gp[k] > m ? m + lim : m - lim
                d1 = gp[k - 1] - tgt; d2 = gp[k] - tgt
                t = d1 / (d1 - d2)
                st = sqrt((d2 * gpe[k - 1]) ^ 2 + (d1 * gpe[k]) ^ 2) / (d1 - d2) ^ 2
                lg = log(g[k]) - log(g[k - 1])
                gl = exp(log(g[k - 1]) + t * lg)
                ty = exp(log(s0[k - 1]) + t * (log(s0[k]) - log(s0[k - 1])))
                printf "gamma_lve=%.6g\ngamma_lve_err=%.3g\ntau_y=%.6g\ni3_lve=%s\n", gl, gl * st * lg, ty, i3[k - 1]
            } else {
                printf "gamma_lve=none\nnote=G%s on its plateau over the whole sweep\ni3_lve=%s\n", "'"'"'", i3[n]
            }
            printf "i3_max=%.6g\n", i3max
        }' "$TSV"
    # the flow point: the first crossing with G' above G'' before it
    cross=$(crossings "$TSV" 1 3 4 5 6 | head -n 1)
    first_above=$(awk -F'\t' 'NR == 2 { print ($3 > $5) ? 1 : 0 }' "$TSV")
    if [ -n "$cross" ] && [ "$first_above" = 1 ]; then
        read -r -a cross_f <<<"$cross"
        set -- "${cross_f[@]}"
        printf 'gamma_f=%s\ngamma_f_err=%s\ng_f=%s\n' "$1" "$2" "$3"
        awk -F'\t' -v gf="$1" 'NR > 1 && $1 + 0 <= gf + 0 { x1 = $1; y1 = $12 }
            NR > 1 && $1 + 0 > gf + 0 && !x2 { x2 = $1; y2 = $12 }
            END { printf "tau_f=%.6g\n", exp(log(y1) + (log(gf) - log(x1)) / (log(x2) - log(x1)) * (log(y2) - log(y1))) }' "$TSV"
    else
        echo "gamma_f=none"
    fi
} > "$TXT.tmp"
ratio=$(awk -F= '$1 == "tau_y" { y = $2 } $1 == "tau_f" { f = $2 }
    END { if (y > 0 && f > 0) printf "tau_f_over_tau_y=%.4g\n", f / y }' "$TXT.tmp")
[ -z "$ratio" ] || echo "$ratio" >> "$TXT.tmp"
mv "$TXT.tmp" "$TXT"
say "$(tr '\n' ' ' < "$TXT")"

val() { awk -F= -v k="$1" '$1 == k { print $2 }' "$TXT"; }
GL=$(val gamma_lve)
GF=$(val gamma_f)
marks=
[ "$GL" = none ] || marks+="set arrow from $GL, graph 0 to $GL, graph 1 nohead dt 2 lc rgb '#2ca02c'
set label 'LVE end' at $GL, graph 0.05 offset 0.5,0 tc rgb '#2ca02c'
"
[ "$GF" = none ] || marks+="set arrow from $GF, graph 0 to $GF, graph 1 nohead dt 3 lc rgb '#9467bd'
set label 'flow point' at $GF, graph 0.12 offset 0.5,0 tc rgb '#9467bd'
"
GP=$OUT/amplitude-sweep.gp
cat > "$GP" << EOF
# Amplitude sweep of $TSV (phi=$PHI, N=$N, omega=$FREQ): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/amplitude-sweep.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod amplitude sweep, {/Symbol f} = $PHI, N = $N, {/Symbol w} = $FREQ'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key top right
set xlabel 'strain amplitude {/Symbol g}_0'
set ylabel "G', G''"
$marks
plot '$TSV' skip 1 using 1:3:4 with yerrorlines pt 7 lc rgb '#1f77b4' title "G'", \\
     '' skip 1 using 1:5:6 with yerrorlines pt 5 lc rgb '#d62728' title "G''"
unset arrow
unset label
set key bottom left
set ylabel '|{/Symbol h}*|'
set y2label 'I_3/I_1'
set y2tics
set logscale y2
set format y2 '10^{%T}'
set ytics nomirror
plot '$TSV' skip 1 using 1:9:10 with yerrorlines pt 7 lc rgb '#ff7f0e' title '|{/Symbol h}*|', \\
     '' skip 1 using 1:13 axes x1y2 with linespoints pt 6 lc rgb '#7f7f7f' title 'I_3/I_1'
unset multiplot
EOF
if has_positive_moduli "$TSV"; then
    plot_png "$GP" "$OUT/amplitude-sweep.png"
else
    rm -f "$OUT/amplitude-sweep.png"
    say "no row with G' > 0 and G'' > 0: nothing to plot on log axes (no PNG)"
fi
say "wrote $TSV, $TXT$([ -f "$OUT/amplitude-sweep.png" ] && echo " and $OUT/amplitude-sweep.png")"
