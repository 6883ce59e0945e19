#!/usr/bin/env bash
# yield-stress.sh: the yield stress from a stress ramp - by the tangent crossing of the
# deformation curve and by the stress where the rate first exceeds a threshold - and,
# given an amplitude sweep's table, the flow point G' = G''.  Units: rheod's
# (docs/model.md: length d, stress k_n, time sqrt(rho d^2 / k_n)).
#
# usage: yield-stress.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                        [--from 1e-4] [--to 3e-2] [--time 2000] [--bins 40]
#                        [--rate-threshold 1e-4] [--low-fit 0.4] [--high-fit 0.15]
#                        [--every 20] [--tau T] [--gamma G] [--max R]
#                        [--flow-point FILE] [--sweep-only] [--param KEY=VALUE]...
#                        [--no-prepare] [--out DIR]
#
# A new sample (unless --no-prepare) at rest (set-rate 0), then one interval:
#   ramp-stress FROM TO time=TIME log      recorded with `follow control every=EVERY`
#                                          (the motor with gamma=0, a time clock, unless
#                                          --gamma is given: it then follows the ramp on a
#                                          solid; the x axis is the measured stress)
# The records are binned by target stress (BINS log bins over [FROM, TO]): per bin the
# mean shear stress sigma, the strain gamma since the start and the mean rate |gdot|.
#
# Analysis:
#   yield_stress_tangent   tau_y: log gamma against log sigma; a line through the lowest
#                          LOW_FIT of the bins (the elastic, linear part) and one through
#                          the highest HIGH_FIT (the flow part); tau_y where they cross.
#                          n/a when the flow tangent's slope is below 2 (no break:
#                          on a log ramp a liquid's strain grows as sigma).
#                          Its error: half the spread of the crossings when both windows
#                          are moved by -+0.05 (LOW +-0.1, HIGH +-0.05), and half a bin
#   yield_stress_threshold the stress of the first bin whose mean |gdot| exceeds
#                          RATE_THRESHOLD; error: half a bin's width (n/a when that is
#                          the first bin: it flows below FROM)
#   flow_point             with --flow-point FILE: the stress amplitude where G' = G''
#                          (tau_f = gamma0 |G*| at the crossing, log-interpolated between
#                          the two rows around it; error: half their difference).  FILE
#                          is a TSV with a header naming an amplitude column (gamma0,
#                          amplitude or strain) and columns G' (gp or Gp) and G'' (gpp or
#                          Gpp), as amplitude-sweep.sh writes; --sweep-only analyses FILE
#                          alone (no daemon)
# A stress that cannot be found says so (value n/a, the reason in the note).
#
# Output in DIR (default yield-stress-phiPHI):
#   ramp.tsv       the control records
#   curve.tsv      target sigma gamma gdot n (one row a bin)
#   results.tsv    quantity symbol value error unit note
#   yield-stress.gp, yield-stress.png   gamma(sigma) log-log with the tangents; |gdot|(sigma)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
FROM=1e-4
TO=3e-2
TIME=2000
BINS=40
THRESHOLD=1e-4
LOW=0.4
HIGH=0.15
EVERY=20
MOTOR=()
FLOW_FILE=
SWEEP_ONLY=0
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "${SAMPLE_OPTIONS[@]}"
    "--from           FROM"
    "--to             TO"
    "--time           TIME"
    "--bins           BINS"
    "--rate-threshold THRESHOLD"
    "--low-fit        LOW"
    "--high-fit       HIGH"
    "--every          EVERY"
    "--tau            MOTOR+tau="
    "--gamma          MOTOR+gamma="
    "--max            MOTOR+max="
    "--flow-point     FLOW_FILE"
    "--sweep-only     SWEEP_ONLY=1"
)
parse_options "$@"
need_positive --from "$FROM"
need_positive --to "$TO"
awk -v a="$FROM" -v b="$TO" 'BEGIN { exit !(b > a) }' || die "--to must exceed --from"
need_positive --time "$TIME"
need_count --bins "$BINS"
[ "$BINS" -ge 8 ] || die "--bins must be at least 8 (two tangents need points)"
need_positive --rate-threshold "$THRESHOLD"
need_positive --low-fit "$LOW"
need_positive --high-fit "$HIGH"
awk -v l="$LOW" -v h="$HIGH" 'BEGIN { exit !(l + h < 1) }' || die "--low-fit + --high-fit must stay below 1"
need_count --every "$EVERY"
if [ -n "$FLOW_FILE" ]; then
    [ -s "$FLOW_FILE" ] || die "--flow-point: no file $FLOW_FILE"
elif [ "$SWEEP_ONLY" = 1 ]; then
    die "--sweep-only needs --flow-point FILE"
fi
OUT=${OUT:-yield-stress-phi$PHI}
mkdir -p "$OUT"
RES=$OUT/results.tsv.part
printf 'quantity\tsymbol\tvalue\terror\tunit\tnote\n' > "$RES"

# flow_point FILE: one results row, the stress amplitude at G' = G''
flow_point() {
    awk -F'\t' -v OFS='\t' "$RESULTS_AWK"'
        NR == 1 {
            for (i = 1; i <= NF; i++) {
                if (!ca && ($i == "gamma0" || $i == "amplitude" || $i == "strain")) ca = i
                if (!cp && ($i == "gp" || $i == "Gp" || $i == "G'\''")) cp = i
                if (!cq && ($i == "gpp" || $i == "Gpp" || $i == "G'\'''\''")) cq = i
            }
            if (!ca || !cp || !cq) { bad = "no amplitude, G'\'' or G'\'''\'' column in the header"; exit }
            next
        }
        num($ca) && num($cp) && num($cq) && $ca > 0 { A[n] = $ca; P[n] = $cp; Q[n] = $cq; n++ }
        END {
            if (bad == "") bad = "G'\'' stays above G'\'''\'' (or below) over the sweep: no flow point"
            for (i = 1; i < n && !found; i++) {
                d1 = P[i - 1] - Q[i - 1]; d2 = P[i] - Q[i]
                if (d1 > 0 && d2 <= 0) {
                    f = d1 / (d1 - d2)
                    la = log(A[i - 1]) + f * (log(A[i]) - log(A[i - 1]))
                    s1 = A[i - 1] * sqrt(P[i - 1]^2 + Q[i - 1]^2); s2 = A[i] * sqrt(P[i]^2 + Q[i]^2)
                    sf = exp(log(s1) + f * (log(s2) - log(s1)))
                    row("flow_point", "tau_f", sf, 0.5 * (s2 > s1 ? s2 - s1 : s1 - s2), "k_n", sprintf("G'\''=G'\'''\'' at gamma0 = %.4g (between rows %d and %d of the sweep)", exp(la), i, i + 1))
                    found = 1
                }
            }
            if (!found) row("flow_point", "tau_f", "n/a", "-", "k_n", bad)
        }' "$1"
}

if [ "$SWEEP_ONLY" = 1 ]; then
    flow_point "$FLOW_FILE" >> "$RES"
    mv "$RES" "$OUT/results.tsv"
    show_results "$OUT/results.tsv"
    say "wrote $OUT/results.tsv"
    exit 0
fi

connect
setup_sample
ctl set-rate 0 > /dev/null
say "phi=$PHI n=$N: stress ramp $FROM -> $TO (log) over $TIME -> $OUT"
# the motor on a time clock unless told otherwise: on a solid the strain clock stretches
# the motor's response to 10 tau at the low rates of the elastic part, and the stress
# then lags a log ramp by half (docs/model.md)
case " ${MOTOR[*]:-} " in *" gamma="*) ;; *) MOTOR+=("gamma=0") ;; esac
follow_prog control "$EVERY" "$OUT/ramp.tsv" ramp-stress "$FROM" "$TO" time="$TIME" log "${MOTOR[@]}"

awk -F'\t' -v OFS='\t' -v lo="$FROM" -v hi="$TO" -v bins="$BINS" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    $c["ptime"] == "nan" { next }
    {
        t = $c["target"] + 0
        b = int(log(t / lo) / log(hi / lo) * bins)
        if (b < 0) b = 0
        if (b >= bins) b = bins - 1
        g = $c["gdot"] + 0
        n[b]++; st[b] += t; ss[b] += $c["sxy"]; sg[b] += $c["pstrain"]; sr[b] += (g < 0 ? -g : g)
    }
    END {
        print "target", "sigma", "gamma", "gdot", "n"
        for (b = 0; b < bins; b++)
            if (n[b]) printf "%.6g\t%.8g\t%.8g\t%.6g\t%d\n", st[b] / n[b], ss[b] / n[b], sg[b] / n[b], sr[b] / n[b], n[b]
    }' "$OUT/ramp.tsv" > "$OUT/curve.tsv.part"
mv "$OUT/curve.tsv.part" "$OUT/curve.tsv"

awk -F'\t' -v OFS='\t' -v low="$LOW" -v high="$HIGH" -v thr="$THRESHOLD" -v lo="$FROM" \
    -v hi="$TO" -v bins="$BINS" "$RESULTS_AWK"'
    # crossing of the tangents over the first l and the last h of the m points (nan if none)
    function fit(i0, i1,    i, k, sx, sy, sxx, sxy, d) {
        k = sx = sy = sxx = sxy = 0
        for (i = i0; i < i1; i++) { k++; sx += X[i]; sy += Y[i]; sxx += X[i] * X[i]; sxy += X[i] * Y[i] }
        d = k * sxx - sx * sx
        if (k < 2 || d == 0) return 0
        B = (k * sxy - sx * sy) / d; A = (sy - B * sx) / k
        return 1
    }
    function cross(l, h,    a1, b1, nl, nh) {
        nl = int(l * m + 0.5); nh = int(h * m + 0.5)
        if (nl < 2 || nh < 2 || nl + nh > m) return "nan"
        if (!fit(0, nl)) return "nan"
        a1 = A; b1 = B
        if (!fit(m - nh, m) || B == b1) return "nan"
        Bl = b1; Al = a1; Bh = B; Ah = A
        return exp((A - a1) / (b1 - B))
    }
    NR > 1 && $2 > 0 && $3 > 0 { X[m] = log($2); Y[m] = log($3); m++ }
    NR > 1 && first == "" && $4 > thr { first = $1; fsig = $2; fbin = NR - 2 }
    END {
        halfbin = 0.5 * log(hi / lo) / bins
        ty = cross(low, high)
        if (ty == "nan") {
            row("yield_stress_tangent", "tau_y", "n/a", "-", "k_n", sprintf("too few bins with positive strain (%d) for two tangents", m))
        } else if (Bh < 2) {
            row("yield_stress_tangent", "tau_y", "n/a", "-", "k_n", sprintf("the flow tangent'\''s slope %.3g is below 2: no break in log gamma(log sigma) (a liquid'\''s strain grows as sigma on a log ramp)", Bh))
        } else {
            al = Al; bl = Bl; ah = Ah; bh = Bh
            mn = mx = ty
            for (dl = -0.1; dl <= 0.1001; dl += 0.1) for (dh = -0.05; dh <= 0.0501; dh += 0.05) {
                c = cross(low + dl, high + dh)
                if (c != "nan") { if (c < mn) mn = c; if (c > mx) mx = c }
            }
            err = sqrt((0.5 * (mx - mn))^2 + (ty * (exp(halfbin) - 1))^2)
            row("yield_stress_tangent", "tau_y", ty, err, "k_n", sprintf("log gamma = %.4g + %.4g log sigma (low) and %.4g + %.4g log sigma (high)", al, bl, ah, bh))
            printf "%.10g %.10g %.10g %.10g\n", al, bl, ah, bh > "/dev/stderr"
        }
        if (first == "")
            row("yield_stress_threshold", "tau_y,thr", "n/a", "-", "k_n", sprintf("|gdot| stays below %g up to the top of the ramp", thr))
        else if (fbin == 0)
            row("yield_stress_threshold", "tau_y,thr", "n/a", "-", "k_n", sprintf("|gdot| > %g from the first bin: it flows below the ramp'\''s start (lower --from)", thr))
        else
            row("yield_stress_threshold", "tau_y,thr", fsig, fsig * (exp(halfbin) - 1), "k_n", sprintf("first bin with |gdot| > %g (target %g)%s", thr, first, Bh < 2 ? "; no break in gamma(sigma): a liquid, this is eta x threshold" : ""))
    }' "$OUT/curve.tsv" >> "$RES" 2> "$OUT/tangents"
[ -z "$FLOW_FILE" ] || flow_point "$FLOW_FILE" >> "$RES"
mv "$RES" "$OUT/results.tsv"
read -r al bl ah bh < "$OUT/tangents" || true
rm -f "$OUT/tangents"
ty=$(awk -F'\t' '$1 == "yield_stress_tangent" { print $3 }' "$OUT/results.tsv")
tt=$(awk -F'\t' '$1 == "yield_stress_threshold" { print $3 }' "$OUT/results.tsv")

GP=$OUT/yield-stress.gp
{
    cat << EOF
# Yield stress from a stress ramp (phi=$PHI, N=$N): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/yield-stress.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod yield stress, {/Symbol f} = $PHI, N = $N, ramp $FROM -> $TO over $TIME'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key top left
set xlabel 'shear stress {/Symbol s}'
set ylabel 'strain {/Symbol g}'
EOF
    [ "$ty" = n/a ] || echo "set arrow from $ty, graph 0 to $ty, graph 1 nohead dt 3 lc rgb '#d62728'"
    awk -F'\t' 'NR > 1 && $3 > 0 { if (lo == "" || $3 < lo) lo = $3; if ($3 > hi) hi = $3 }
        END { if (lo != "") printf "set yrange [%g:%g]\n", lo / 3, hi * 3 }' "$OUT/curve.tsv"
    printf "plot '%s' skip 1 using 2:(\$3 > 0 ? \$3 : 1/0) with linespoints pt 7 ps 0.7 lc rgb '#1f77b4' title '{/Symbol g}({/Symbol s})'" "$OUT/curve.tsv"
    if [ -n "${al:-}" ]; then
        printf ", \\\\\n     exp(%s + %s * log(x)) dt 2 lc rgb '#2ca02c' title 'tangents', exp(%s + %s * log(x)) dt 2 lc rgb '#2ca02c' notitle" "$al" "$bl" "$ah" "$bh"
    fi
    echo
    echo "unset arrow"
    echo "set autoscale y"
    echo "set ylabel '|{/Symbol g}dot|'"
    [ "$tt" = n/a ] || echo "set arrow from $tt, graph 0 to $tt, graph 1 nohead dt 3 lc rgb '#d62728'"
    printf "plot '%s' skip 1 using 2:(\$4 > 0 ? \$4 : 1/0) with linespoints pt 7 ps 0.7 lc rgb '#9467bd' title '|{/Symbol g}dot|({/Symbol s})', %s dt 2 lc rgb '#000000' title 'threshold'\n" "$OUT/curve.tsv" "$THRESHOLD"
    echo "unset multiplot"
} > "$GP"
plot_to "$GP" "$OUT/yield-stress.png"
show_results "$OUT/results.tsv"
say "wrote $OUT/results.tsv, $OUT/curve.tsv$([ -f "$OUT/yield-stress.png" ] && echo " and $OUT/yield-stress.png")"
