#!/usr/bin/env bash
# flow-curve.sh: the steady flow curve sigma(gdot) of rheod's sample at one area fraction.
#
# usage: flow-curve.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                      [--rates "1e-2 3e-3 1e-3 3e-4 1e-4"] [--skip-strain 1]
#                      [--measure-strain 2] [--max-rounds 5] [--param KEY=VALUE]...
#                      [--no-prepare] [--out DIR]
#
# A new sample (set-n, set-param, set-phi, prepare; --no-prepare keeps the daemon's), then
# for each rate, from the highest to the lowest:
#   set-rate GDOT; run strain=SKIP; wait        the transient after the change of rate
#   reset-stats; run strain=MEASURE; wait       the measurement window
#   get-stress                                  sigma, p and their errors
# When get-stress says steady=0, that window counts as transient too: reset-stats and one
# more window, up to --max-rounds windows in all (the last one is kept, steady or not).
#
# Output in DIR (default flow-curve-phiPHI):
#   flow-curve.tsv   gdot sigma sigma_err p p_err eta eta_err mu_eff mu_eff_err steady
#                    reliable (header line, tab-separated; steady and reliable are
#                    get-stress's flags: 1, 0, or nan when not reported; reliable=0 says
#                    the window was too short for a trustworthy error bar)
#   flow-curve.log   every get-stress reply as received, after "gdot=... round=..."
#   flow-curve.gp    the gnuplot script; flow-curve.png: log-log sigma(gdot) with error
#                    bars, and eta(sigma)
#
# Errors: gdot is prescribed (exact), so eta = sigma/gdot has eta_err = sigma_err/gdot;
# mu_eff = sigma/p takes rheod's mu_eff_err when it reports one (> 0), else sigma and p are
# treated as independent: mu_err = |mu| sqrt((sigma_err/sigma)^2 + (p_err/p)^2), which
# overstates the error when sigma and p fluctuate together, as they usually do.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
RATES="1e-2 3e-3 1e-3 3e-4 1e-4"
SKIP=1
MEASURE=2
MAX_ROUNDS=5
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi            PHI"
    "--n              N"
    "--rates          RATES"
    "--skip-strain    SKIP"
    "--measure-strain MEASURE"
    "--max-rounds     MAX_ROUNDS"
    "--param          PARAMS+"
    "--out            OUT"
    "--no-prepare     PREPARE=0"
)
parse_options "$@"
OUT=${OUT:-flow-curve-phi$PHI}
mkdir -p "$OUT"
TSV=$OUT/flow-curve.tsv
LOG=$OUT/flow-curve.log

connect
setup_sample
say "phi=$PHI n=$N, rates: $(rates_down "$RATES" | tr '\n' ' ')-> $OUT"

printf 'gdot\tsigma\tsigma_err\tp\tp_err\teta\teta_err\tmu_eff\tmu_eff_err\tsteady\treliable\n' \
    > "$TSV"
: > "$LOG"
for gdot in $(rates_down "$RATES"); do
    ctl set-rate "$gdot" > /dev/null
    run_wait strain="$SKIP"
    round=1
    while :; do
        ctl reset-stats > /dev/null
        run_wait strain="$MEASURE"
        reply=$(ctl get-stress)
        printf 'gdot=%s round=%s %s\n' "$gdot" "$round" "$reply" >> "$LOG"
        steady=$(kv steady "$reply")
        if [ "${steady:-1}" != 0 ] || [ "$round" -ge "$MAX_ROUNDS" ]; then break; fi
        say "gdot=$gdot: not steady after window $round, measuring again"
        round=$((round + 1))
    done
    [ "${steady:-1}" != 0 ] || say "gdot=$gdot: still not steady after $round windows"
    # One row from the reply's keys; awk does the error propagation.
    printf '%s\n' "$reply" | awk -v gdot="$gdot" -v OFS='\t' -v OFMT=%.10g '
        {
            for (i = 2; i <= NF; i++) {
                e = index($i, "=")
                if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1)
            }
            s = v["sxy"] + 0; se = v["sxy_err"] + 0; p = v["p"] + 0; pe = v["p_err"] + 0
            mu = (p != 0) ? s / p : "nan"
            if (("mu_eff_err" in v) && v["mu_eff_err"] + 0 > 0) mue = v["mu_eff_err"] + 0
            else if (s != 0 && p != 0) mue = sqrt((se / s)^2 + (pe / p)^2) * (mu < 0 ? -mu : mu)
            else mue = "nan"
            st = ("steady" in v) ? v["steady"] : "nan"
            rel = ("reliable" in v) ? v["reliable"] : "nan"
            print gdot, s, se, p, pe, s / gdot, se / gdot, mu, mue, st, rel
        }' >> "$TSV"
    say "$(tail -n 1 "$TSV" | awk '{ printf "gdot=%s sigma=%.4g +- %.2g  eta=%.4g  mu=%.4g", $1, $2, $3, $6, $8 }')"
done

GP=$OUT/flow-curve.gp
cat > "$GP" << EOF
# Flow curve of $TSV (phi=$PHI, N=$N): gnuplot $GP
$(png_terminal 1200 500)
set output '$OUT/flow-curve.png'
set datafile separator tab
set multiplot layout 1,2 title 'rheod flow curve, {/Symbol f} = $PHI, N = $N'
set logscale xy
set format x '10^{%T}'
set format y '10^{%T}'
set key top left
set xlabel 'shear rate {/Symbol g}dot'
set ylabel 'shear stress {/Symbol s}'
plot '$TSV' skip 1 using 1:2:3 with yerrorbars pt 7 lc rgb '#1f77b4' title '{/Symbol s}({/Symbol g}dot)', \\
     '' skip 1 using 1:2 with lines lc rgb '#1f77b4' notitle
set xlabel 'shear stress {/Symbol s}'
set ylabel 'viscosity {/Symbol h} = {/Symbol s}/{/Symbol g}dot'
plot '$TSV' skip 1 using 2:6:3:7 with xyerrorbars pt 7 lc rgb '#d62728' title '{/Symbol h}({/Symbol s})', \\
     '' skip 1 using 2:6 with lines lc rgb '#d62728' notitle
unset multiplot
EOF
plot "$GP"
say "wrote $TSV$([ -f "$OUT/flow-curve.png" ] && echo " and $OUT/flow-curve.png")"
