#!/usr/bin/env bash
# switching.sh: the switching between a flowing and a jammed state in a campaign's streamed
# stress series, with thresholds the user chooses, and the series themselves in one figure.
#
# usage: switching.sh DIR --low X --high Y [--phis PHI,...] [--only REGEX] [--name NAME]
#                     [--figdir FIGDIR]
#
# For every finished point of DIR (a campaign directory, run-campaign.sh) that streamed its
# stress (observe=series: DIR/points/ID/series.tsv), at the area fractions of --phis when
# given, and whose id matches --only (an extended regular expression) when given,
# `rheod-series switches series.tsv --low X --high Y`: the sample is fluid once sxy
# falls below X, solid once it rises above Y (two thresholds, so that noise about one of
# them is no switch), and the tool counts the switches and the dwell strains of each state.
# collect.sh's columns use --auto (thresholds at the peaks of a bimodal fit of the series),
# which finds none where one state dominates the window or the distribution is not
# cleanly bimodal; fixed thresholds between the two states' stresses still see the
# excursions.  Writes
#   DIR/switching-NAME.tsv   id phi rate n low high sigma_mean switches rate_strain n_solid
#                            dwell_solid dwell_solid_err frac_solid n_fluid dwell_fluid
#                            dwell_fluid_err frac_fluid strain (dwells in strain; a state
#                            cut by the window's ends is in the fractions, not the dwells)
#   FIGDIR/NAME.png          sxy against strain of each point (a row per phi, a column per
#                            rate, log stress), the thresholds dashed, the solid fraction
#                            in each panel's title; data and script in DIR/figdata/NAME.*
#                            (a row per ladder: where several share a phi, as seeds or
#                            two models of one campaign do, each panel's title names it)
# NAME defaults to switching; FIGDIR to docs/reproduction of this source tree (installed:
# figures/ here).  Without gnuplot the table is still written.
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

DIR=
LOW=
HIGH=
PHIS=
ONLY=
NAME=switching
FIGDIR=$CAMPAIGN_FIG_DIR
USAGE="usage: switching.sh DIR --low X --high Y [--phis PHI,...] [--only REGEX] [--name NAME] [--figdir FIGDIR]"
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --low | --high | --phis | --only | --name | --figdir)
        [[ $# -ge 2 && $2 != --* ]] || die "$1 needs a value"
        case $1 in
        --low) LOW=$2 ;;
        --high) HIGH=$2 ;;
        --phis) PHIS=$2 ;;
        --only) ONLY=$2 ;;
        --name) NAME=$2 ;;
        --figdir) FIGDIR=$2 ;;
        esac
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *)
        [ -z "$DIR" ] || die "one campaign directory, not more ($1)"
        DIR=$1
        shift
        ;;
    esac
done
[[ -n $DIR && -n $LOW && -n $HIGH ]] || die "$USAGE (--help for more)"
NUM='[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?'
[[ $LOW =~ ^$NUM$ && $HIGH =~ ^$NUM$ ]] || die "--low and --high are numbers (stresses), not '$LOW', '$HIGH'"
awk -v a="$LOW" -v b="$HIGH" 'BEGIN { exit !(a > 0 && b > a) }' || die "need 0 < --low < --high (got $LOW, $HIGH)"
[[ $NAME =~ ^[A-Za-z0-9._-]+$ ]] || die "--name: letters, digits, '.', '_' and '-' only, not '$NAME'"
[ -z "$PHIS" ] || [[ $PHIS =~ ^$NUM(,$NUM)*$ ]] || die "--phis: area fractions separated by commas, not '$PHIS'"
[ -z "$ONLY" ] || require_ere --only "$ONLY"
[ -d "$DIR/points" ] || die "$DIR is not a campaign directory (no points/)"
DIR=$(cd "$DIR" && pwd)
TOOL=
for c in "$(command -v rheod-series 2> /dev/null || true)" "$CAMPAIGN_BIN_DIR/rheod-series"; do
    if [ -n "$c" ] && [ -x "$c" ]; then TOOL=$c; break; fi
done
[ -n "$TOOL" ] || die "no rheod-series (build it, or put it on PATH)"

OUT=$DIR/switching-$NAME.tsv
FD=$DIR/figdata
mkdir -p "$FD"
COLS="low high switches rate_strain n_solid dwell_strain_solid dwell_strain_solid_err frac_solid n_fluid dwell_strain_fluid dwell_strain_fluid_err frac_fluid strain"
{
    printf 'id\tphi\trate\tn\tlow\thigh\tsigma_mean\tswitches\trate_strain\tn_solid\tdwell_solid\tdwell_solid_err\tfrac_solid\tn_fluid\tdwell_fluid\tdwell_fluid_err\tfrac_fluid\tstrain\n'
    for pd in "$DIR"/points/*/; do
        pd=${pd%/}
        [[ -f $pd/done && -s $pd/series.tsv && -f $pd/point.txt ]] || continue
        [[ -z $ONLY || ${pd##*/} =~ $ONLY ]] || continue
        spec=$(grep -v '^#' "$pd/point.txt" | head -n 1)
        phi=$(spec_get phi "$spec")
        if [ -n "$PHIS" ]; then
            awk -v p="$phi" -v l="$PHIS" 'BEGIN { n = split(l, P, ","); for (i = 1; i <= n; i++) if (P[i] + 0 == p + 0) exit 0; exit 1 }' || continue
        fi
        res=$("$TOOL" switches "$pd/series.tsv" --low "$LOW" --high "$HIGH") ||
            die "rheod-series failed on $pd/series.tsv"
        mean=$(awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "sxy") c = i; next } c { s += $c; n++ }
            END { if (n) printf "%.6g", s / n; else print "nan" }' "$pd/series.tsv")
        printf '%s\n' "$res" | awk -F'\t' -v OFS='\t' -v keys="$COLS" -v id="${pd##*/}" -v phi="$phi" \
            -v rate="$(spec_get rate "$spec")" -v n="$(spec_get n "$spec")" -v mean="$mean" '
            NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
            NR == 2 {
                line = id OFS phi OFS rate OFS n
                nk = split(keys, K, " ")
                for (i = 1; i <= nk; i++) {
                    line = line OFS ((K[i] in h) ? $h[K[i]] : "nan")
                    if (K[i] == "high") line = line OFS mean
                }
                print line
            }'
    done | sort -t $'\t' -k2,2g -k3,3g
} > "$OUT.tmp"
mv -f "$OUT.tmp" "$OUT"
npts=$(($(wc -l < "$OUT") - 1))
[ "$npts" -gt 0 ] || die "no finished point of $DIR streamed its stress${PHIS:+ at phi = $PHIS}${ONLY:+ with an id matching $ONLY} (observe=series)"
awk -F'\t' 'NR > 1 { printf "%s: %s switches (%.3g per strain), solid %.0f%% of the window, dwell solid %.3g +- %.2g, fluid %.3g +- %.2g\n",
    $1, $8, $9, 100 * $13, $11, $12, $15, $16 }' "$OUT"
say "wrote $OUT ($npts points)"

# ---- the figure: one panel per point, a row per ladder (the id without its rate: phi,
# then N, seed, dt, model), ordered by phi; a column per rate, highest first
if ! command -v gnuplot > /dev/null 2>&1; then
    say "gnuplot not found: no figure (apt-get install gnuplot-nox)"
    exit 0
fi
mkdir -p "$FIGDIR"
FIGDIR=$(cd "$FIGDIR" && pwd)
GP=$FD/$NAME.gp
# one stress range for every panel (the positive stresses of all the series shown)
YR=$(tail -n +2 "$OUT" | cut -f 1 | while read -r id; do
    awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "sxy") c = i; next } c && $c > 0 { print $c }' "$DIR/points/$id/series.tsv"
done | awk 'NR == 1 || $1 < lo { lo = $1 } NR == 1 || $1 > hi { hi = $1 } END { if (NR) printf "%.3g:%.3g", lo / 1.5, hi * 1.5 }')
# row key, phi, rate, id: one line per point
tail -n +2 "$OUT" | awk -F'\t' -v OFS='\t' '{ k = $1; sub(/_rate[^_]*/, "", k); print k, $2, $3, $1 }' |
    sort -t $'\t' -k2,2g -k1,1 > "$FD/$NAME.rows"
ROWS=$(cut -f 1,2 "$FD/$NAME.rows" | uniq)
nphi=$(printf '%s\n' "$ROWS" | wc -l)
nrate=$(tail -n +2 "$OUT" | cut -f 3 | sort -u -g | wc -l)
# several rows at one phi (seeds, models, sizes): each panel's title names its ladder
LABELS=0
[ "$nphi" = "$(cut -f 2 "$FD/$NAME.rows" | sort -u -g | wc -l)" ] || LABELS=1
PANEL_W=$((LABELS ? 620 : 420)) # pixels: a title that names its ladder is longer
{
    echo "# switching.sh $DIR --low $LOW --high $HIGH: gnuplot $GP"
    if gnuplot -e 'set terminal' 2>&1 | grep -q pngcairo; then
        echo "set terminal pngcairo size $((PANEL_W * nrate)),$((300 * nphi + 60)) font 'sans,10'"
    else
        echo "set terminal png size $((PANEL_W * nrate)),$((300 * nphi + 60))"
    fi
    echo "set output '$FIGDIR/.$NAME.png.tmp'"
    echo "set datafile separator tab"
    echo "set multiplot layout $nphi,$nrate title 'stress against strain; dashed: the thresholds $LOW (fluid below) and $HIGH (solid above)'"
    echo "set logscale y; set format y '10^{%T}'; set xlabel 'strain'; set ylabel '{/Symbol s}_{xy}'"
    [ -z "$YR" ] || echo "set yrange [$YR]"
    echo "set arrow 1 from graph 0, first $LOW to graph 1, first $LOW nohead dt 2 lc rgb '#2ca02c'"
    echo "set arrow 2 from graph 0, first $HIGH to graph 1, first $HIGH nohead dt 2 lc rgb '#d62728'"
    while IFS=$'\t' read -r key phi; do
        # the ladder's name after its phi (n2500_seed4_dt0.19 -> "n2500 seed4 dt0.19")
        label=
        if [ $LABELS = 1 ] && [[ $key == *_* ]]; then
            label=${key#*_}
            label=" (${label//_/ })"
        fi
        for rate in $(tail -n +2 "$OUT" | cut -f 3 | sort -u -g -r); do
            pid=$(awk -F'\t' -v k="$key" -v r="$rate" '$1 == k && $3 + 0 == r + 0 { print $4; exit }' "$FD/$NAME.rows")
            if [ -z "$pid" ]; then
                echo "set multiplot next"
                continue
            fi
            row=$(awk -F'\t' -v id="$pid" 'NR > 1 && $1 == id { print; exit }' "$OUT")
            IFS=$'\t' read -r id _ _ _ _ _ _ sw _ _ _ _ fs _ <<< "$row"
            col=$(head -n 1 "$DIR/points/$id/series.tsv" | tr '\t' '\n' | grep -nx sxy | cut -d: -f1)
            xcol=$(head -n 1 "$DIR/points/$id/series.tsv" | tr '\t' '\n' | grep -nx strain | cut -d: -f1)
            if [[ $fs =~ ^$NUM$ ]]; then
                echo "set title sprintf('{/Symbol f} = $phi$label, {/Symbol g}dot = $rate: $sw switches, solid %.0f%%', 100 * $fs)"
            else
                echo "set title '{/Symbol f} = $phi$label, {/Symbol g}dot = $rate: $sw switches'"
            fi
            echo "plot '$DIR/points/$id/series.tsv' skip 1 using $xcol:$col with lines lc rgb '#1f77b4' notitle"
        done
    done <<< "$ROWS"
    echo "unset multiplot"
} > "$GP"
if ! gnuplot "$GP"; then
    rm -f "$FIGDIR/.$NAME.png.tmp"
    die "gnuplot failed on $GP"
fi
mv -f "$FIGDIR/.$NAME.png.tmp" "$FIGDIR/$NAME.png"
sed -i "s|$FIGDIR/.$NAME.png.tmp|$FIGDIR/$NAME.png|" "$GP" # the script remakes the figure itself
say "wrote $FIGDIR/$NAME.png"
