#!/usr/bin/env bash
# shear-ramp.sh: ramp the shear rate up and back down and record the stress on the way,
# to see hysteresis (a loop between the two branches of sigma(gdot)).
#
# usage: shear-ramp.sh [--socket PATH | --tcp HOST:PORT] [--phi 0.79] [--n 1000]
#                      [--from 1e-4] [--to 3e-2] [--ramp-strain 5] [--preshear 1]
#                      [--dstrain X | --every K] [--lin] [--bins K]
#                      [--param KEY=VALUE]... [--no-prepare] [--out DIR]
#
# (With the default parameters the sample turns unstable near gdot = 0.1: the springs are
# too soft or dt too large there. Keep --to below that, or change kn/dt with --param.)
#
# A new sample (unless --no-prepare), sheared at FROM for the --preshear strain, then two
# programmes, each over --ramp-strain of strain:
#   up    ramp-shear FROM TO strain=S log
#   down  ramp-shear TO FROM strain=S log           (lin instead of log with --lin)
# The stress stream is subscribed on the same connection before each ramp starts
# (`rheoctl follow stress ... --then 'ramp-shear ...' --until-event finished,...`), so
# every record of the ramp is kept: one every dstrain of strain (default S/1000) or every K
# steps with --every.
#
# Output in DIR (default shear-ramp-phiPHI):
#   up-stream.tsv, down-stream.tsv  the raw records (step time strain gdot sxy p n1)
#   ramp-up.tsv, ramp-down.tsv      records averaged in bins of the rate: K per decade of
#                                   gdot (default 5), or with --lin K equal bins between
#                                   FROM and TO (default 20): gdot sigma sigma_err p n
#                                   (sigma_err = sd/sqrt(n), records taken as independent)
#   hysteresis.txt                  area between the branches, sum over the bins both have
#                                   of (sigma_up - sigma_down) dlog10(gdot) (dgdot with --lin)
#   shear-ramp.gp, shear-ramp.png   sigma against gdot, log-log: both branches
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

PHI=0.79
N=1000
FROM=1e-4
TO=3e-2
RAMP_STRAIN=5
PRESHEAR=1
SAMPLING=
MODE=log
BINS=
PREPARE=1
PARAMS=()
OUT=

# the options (parse_options in common.sh); defaults above, checks below
OPTIONS=(
    "--phi         PHI"
    "--n           N"
    "--from        FROM"
    "--to          TO"
    "--ramp-strain RAMP_STRAIN"
    "--preshear    PRESHEAR"
    "--dstrain     SAMPLING:dstrain="
    "--every       SAMPLING:every="
    "--bins        BINS"
    "--param       PARAMS+"
    "--out         OUT"
    "--no-prepare  PREPARE=0"
    "--lin         MODE=lin"
)
parse_options "$@"
OUT=${OUT:-shear-ramp-phi$PHI}
[ -n "$BINS" ] || { [ "$MODE" = log ] && BINS=5 || BINS=20; }
SAMPLING=${SAMPLING:-dstrain=$(awk -v s="$RAMP_STRAIN" 'BEGIN { printf "%.6g", s / 1000 }')}
mkdir -p "$OUT"

connect
setup_sample
say "phi=$PHI n=$N: $FROM -> $TO -> $FROM, $RAMP_STRAIN strain each way ($MODE), $SAMPLING"
ctl set-rate "$FROM" > /dev/null
[ "$PRESHEAR" = 0 ] || run_wait strain="$PRESHEAR"

# ramp BRANCH A B: one ramp from rate A to rate B, its records in DIR/BRANCH-stream.tsv.
ramp() {
    local events=$OUT/$1-events.log
    "$RHEOCTL" "${CONN[@]}" follow stress "$SAMPLING" \
        --then "ramp-shear $2 $3 strain=$RAMP_STRAIN $MODE" \
        --until-event finished,stopped,unstable > "$OUT/$1-stream.tsv" 2> "$events" ||
        die "$1 ramp failed: $(tail -n 3 "$events")"
    grep -q '^event finished' "$events" ||
        die "$1 ramp did not finish: $(grep '^event' "$events" | tail -n 1)"
    say "$1: $(($(wc -l < "$OUT/$1-stream.tsv") - 1)) records"
}
ramp up "$FROM" "$TO"
ramp down "$TO" "$FROM"

# Bin index of a rate, shared by the binning and the matching of the branches: rounded
# log10(gdot)*K, or with --lin the rounded (gdot - min)/width.
BIN_FN='function binof(g) {
    if (mode == "log") return int(log(g) / log(10) * per + 1e6 + 0.5) - 1e6
    lo = (from < to) ? from : to; w = ((from < to) ? to - from : from - to) / per
    return int((g - lo) / w + 0.5)
}'

# bin STREAM: mean sxy and p per bin of the rate. Columns are found by name in the header.
bin() {
    awk -v mode="$MODE" -v per="$BINS" -v from="$FROM" -v to="$TO" -v OFS='\t' -v OFMT=%.10g "$BIN_FN"'
        NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        {
            g = $col["gdot"] + 0; s = $col["sxy"] + 0; p = $col["p"] + 0
            if (mode == "log" && g <= 0) next
            b = binof(g)
            n[b]++; ss[b] += s; s2[b] += s * s; ps[b] += p; gs[b] += (mode == "log") ? log(g) : g
        }
        END {
            print "gdot", "sigma", "sigma_err", "p", "n"
            for (b in n) {
                m = ss[b] / n[b]
                var = n[b] > 1 ? (s2[b] - n[b] * m * m) / (n[b] - 1) : 0
                g = gs[b] / n[b]
                if (mode == "log") g = exp(g)
                print g, m, (var > 0 ? sqrt(var / n[b]) : 0), ps[b] / n[b], n[b]
            }
        }' "$1" | { read -r header; echo "$header"; sort -g; }
}
bin "$OUT/up-stream.tsv" > "$OUT/ramp-up.tsv"
bin "$OUT/down-stream.tsv" > "$OUT/ramp-down.tsv"

# The loop's area, over the rates both branches cover (matched by rounded bin centre).
awk -v mode="$MODE" -v per="$BINS" -v from="$FROM" -v to="$TO" "$BIN_FN"'
    FNR == 1 { f++; next }
    {
        k = binof($1)
        if (f == 1) { up[k] = $2; x[k] = (mode == "log") ? log($1) / log(10) : $1 }
        else if (k in up) { dn[k] = $2 }
    }
    END {
        n = 0
        for (k in dn) { n++; key[n] = x[k]; d[n] = up[k] - dn[k] }
        # insertion sort by the rate, then the trapezoid rule
        for (i = 2; i <= n; i++) for (j = i; j > 1 && key[j] < key[j-1]; j--) {
            t = key[j]; key[j] = key[j-1]; key[j-1] = t; t = d[j]; d[j] = d[j-1]; d[j-1] = t
        }
        area = 0
        for (i = 2; i <= n; i++) area += (key[i] - key[i-1]) * (d[i] + d[i-1]) / 2
        printf "area=%.6g bins=%d unit=%s\n", area, n, (mode == "log") ? "sigma*decade" : "sigma*gdot"
    }' "$OUT/ramp-up.tsv" "$OUT/ramp-down.tsv" > "$OUT/hysteresis.txt"
say "hysteresis: $(cat "$OUT/hysteresis.txt")"

GP=$OUT/shear-ramp.gp
# Columns of the raw streams, by name.
colnum() { head -n 1 "$OUT/up-stream.tsv" | tr '\t' '\n' | grep -nx "$1" | cut -d: -f1; }
GCOL=$(colnum gdot)
SCOL=$(colnum sxy)
cat > "$GP" << EOF
# Shear-rate ramp up and down (phi=$PHI, N=$N): gnuplot $GP
$(png_terminal 800 600)
set output '$OUT/shear-ramp.png'
set datafile separator tab
set title 'rheod shear ramp, {/Symbol f} = $PHI, N = $N: $(cut -d' ' -f1 "$OUT/hysteresis.txt")'
$([ "$MODE" = log ] && echo "set logscale xy" || echo "set logscale y")
set format y '10^{%T}'
set key top left
set xlabel 'shear rate {/Symbol g}dot'
set ylabel 'shear stress {/Symbol s}'
plot '$OUT/up-stream.tsv' skip 1 using $GCOL:$SCOL with points pt 7 ps 0.2 lc rgb '#f4a3a3' notitle, \\
     '$OUT/down-stream.tsv' skip 1 using $GCOL:$SCOL with points pt 7 ps 0.2 lc rgb '#a3c4f4' notitle, \\
     '$OUT/ramp-up.tsv' skip 1 using 1:2:3 with yerrorlines pt 7 lc rgb '#d62728' title 'up', \\
     '$OUT/ramp-down.tsv' skip 1 using 1:2:3 with yerrorlines pt 5 lc rgb '#1f77b4' title 'down'
EOF
plot "$GP"
say "wrote $OUT/ramp-up.tsv $OUT/ramp-down.tsv$([ -f "$OUT/shear-ramp.png" ] && echo " $OUT/shear-ramp.png")"
