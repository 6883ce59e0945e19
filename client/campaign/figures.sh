#!/usr/bin/env bash
# figures.sh: the paper's six figures from a campaign directory, as PNGs (gnuplot).
#
# usage: figures.sh DIR [--figdir FIGDIR] [--prefix NAME] [--corr-phi PHI]
#                   [--hist-rate RATE] [--series-phi PHI] [--only REGEX]
#
# Reads DIR/results.tsv (collect.sh; run first if it is missing; with --only just its
# points whose id matches the extended regular expression: one model of a campaign that
# holds two at the same phi, rate and N, as the deep one does) and the tables of the
# points (DIR/points/ID/hist-log.tsv, corr.tsv, series.tsv) and writes, into FIGDIR
# (default: docs/reproduction of this source tree; installed: figures/ here),
# NAME-fig1-flow.png ... NAME-fig6-dissipation.png, NAME being the campaign's (DIR's name
# without "campaign-"):
#   fig1-flow          sigma(gdot) per phi, log-log, error bars; beside it sigma/p
#   fig2-viscosity     eta = sigma/gdot against sigma per phi
#   fig3-distribution  P(ln sigma) at one rate (--hist-rate; default the lowest rate that
#                      at least two phi share) for each phi; beside it (the paper's inset)
#                      the stress against strain of the most bimodal of them (by Sarle's
#                      coefficient; or --series-phi) when its series was streamed
#   fig4-corr          C_v(x) at one phi (--corr-phi; default the phi with the most
#                      correlation curves) for each rate; beside it the same, log scale
#   fig5-xi            xi(gdot) per phi (points whose fit converged); beside it the
#                      integral length xi_int = int_0^{x_0} C_v dx with error bars (a
#                      length at every point; x_0, the first zero, dashed) and the
#                      position of the minimum (Olsson-Teitel's length)
#   fig6-dissipation   Gamma/(N gdot^2) against xi^2, the same against xi_int^2, and eta
#                      from the stress (lines) with eta_v = Gamma/(L^2 gdot^2) from the
#                      drag dissipation (symbols) against gdot
# The data and gnuplot scripts of each figure stay in DIR/figdata/ (gnuplot
# DIR/figdata/figK.gp remakes one).  Errors are one standard error (rheod's block
# averages; see collect.sh for the derived ones).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

DIR=
FIGDIR=$CAMPAIGN_FIG_DIR
PREFIX=
CORR_PHI=
HIST_RATE=
SERIES_PHI=
ONLY=
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --figdir | --prefix | --corr-phi | --hist-rate | --series-phi | --only)
        [ $# -ge 2 ] || die "$1 needs a value"
        case $1 in
        --figdir) FIGDIR=$2 ;;
        --prefix) PREFIX=$2 ;;
        --corr-phi) CORR_PHI=$2 ;;
        --hist-rate) HIST_RATE=$2 ;;
        --series-phi) SERIES_PHI=$2 ;;
        --only) ONLY=$2 ;;
        esac
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *) DIR=$1; shift ;;
    esac
done
[ -n "$DIR" ] || die "usage: figures.sh DIR [--figdir FIGDIR] (--help for more)"
[ -d "$DIR/points" ] || die "$DIR is not a campaign directory"
command -v gnuplot > /dev/null 2>&1 || die "gnuplot is not installed (apt-get install gnuplot-nox)"
DIR=$(cd "$DIR" && pwd)
[ -f "$DIR/results.tsv" ] || "$CAMPAIGN_LIB_DIR/collect.sh" "$DIR"
RES=$DIR/results.tsv
[ "$(wc -l < "$RES")" -gt 1 ] || die "$RES has no finished point"
if [ -n "$ONLY" ]; then
    require_ere --only "$ONLY"
    work=$(mktemp -d "${TMPDIR:-/tmp}/figures.XXXXXX")
    trap 'rm -rf "$work"' EXIT
    # the regex through the environment: awk -v would take its backslashes as escapes
    RE=$ONLY awk -F'\t' 'BEGIN { re = ENVIRON["RE"] } NR == 1 { for (i = 1; i <= NF; i++) if ($i == "id") k = i; print; next }
        k && $k ~ re' "$RES" > "$work/results.tsv"
    RES=$work/results.tsv
    [ "$(wc -l < "$RES")" -gt 1 ] || die "--only: no finished point of $DIR/results.tsv has an id matching '$ONLY'"
fi
# the points drawn (results.tsv's ids), one per line
SELECTED=$(awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "id") k = i; next } k { print $k }' "$RES")
NAME=$(basename "$DIR")
PREFIX=${PREFIX:-${NAME#campaign-}}
mkdir -p "$FIGDIR" "$DIR/figdata"
FIGDIR=$(cd "$FIGDIR" && pwd)
FD=$DIR/figdata
rm -f "$FD"/*.tsv "$FD"/*.gp

if gnuplot -e 'set terminal' 2>&1 | grep -q pngcairo; then
    term() { echo "set terminal pngcairo size $1,$2 font 'sans,11' linewidth 1.3"; }
else
    term() { echo "set terminal png size $1,$2"; }
fi
# Ten distinguishable colours, one per area fraction (as many as the paper's Fig. 1)
STYLE="set linetype 1 lc rgb '#1f77b4' pt 7
set linetype 2 lc rgb '#ff7f0e' pt 5
set linetype 3 lc rgb '#2ca02c' pt 9
set linetype 4 lc rgb '#d62728' pt 11
set linetype 5 lc rgb '#9467bd' pt 13
set linetype 6 lc rgb '#8c564b' pt 7
set linetype 7 lc rgb '#e377c2' pt 5
set linetype 8 lc rgb '#7f7f7f' pt 9
set linetype 9 lc rgb '#bcbd22' pt 11
set linetype 10 lc rgb '#17becf' pt 13
set linetype cycle 10
set grid back lc rgb '#dddddd'
set key box opaque samplen 2 spacing 1.1"
LOGX="set logscale x; set format x '10^{%T}'"
LOGY="set logscale y; set format y '10^{%T}'"

# select COLS [AWK-CONDITION]: the named columns of results.tsv, rows where the condition
# holds (the columns are awk variables by name: phi, rate, n, ...), sorted by rate.
select_rows() {
    awk -F'\t' -v cols="$1" -v OFS='\t' '
        NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; nc = split(cols, C, ","); next }
        {
            phi = $h["phi"]; rate = $h["rate"]; n = $h["n"]; id = $h["id"]
            if (!('"${2:-1}"')) next
            line = ""
            for (i = 1; i <= nc; i++) line = line (i > 1 ? OFS : "") $h[C[i]]
            print rate "\t" line
        }' "$RES" | sort -t $'\t' -k1,1g | cut -f 2-
}
# the distinct values of one column, in numeric order
distinct() { awk -F'\t' -v c="$1" 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next } { print $h[c] }' "$RES" | sort -g -u; }
same() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-6 * (a < 0 ? -a : a)) }'; }

# finite COL FILE...: whether any of the tables has a finite number in column COL
finite() {
    local c=$1
    shift
    awk -F'\t' -v c="$c" 'FNR == 1 { k = 0; for (i = 1; i <= NF; i++) if ($i == c) k = i; next }
        k && $k ~ /^[-+]?[0-9.]/ && $k !~ /inf/ { found = 1; exit } END { exit !found }' "$@"
}
# empty_panel MESSAGE XRANGE [YRANGE]: a panel that says why it has no data
empty_panel() {
    printf "set label 9 \"%s\" at graph 0.5,0.5 center font ',12'\nplot %s%s NaN notitle\nunset label 9\n" \
        "$1" "$2" "${3:-[0:1]}"
}
RMIN=$(distinct rate | head -n 1)
RMAX=$(distinct rate | tail -n 1)
XR="[$(awk -v a="$RMIN" 'BEGIN { print a / 2 }'):$(awk -v a="$RMAX" 'BEGIN { print a * 2 }')]"
NS=$(distinct n | wc -l)
# the groups of points: one per (phi, n); files and titles for gnuplot
GROUPS_=()
while read -r phi; do
    for n in $(distinct n); do
        rows=$(select_rows id "phi == $phi && n == $n" | wc -l)
        [ "$rows" -gt 0 ] && GROUPS_+=("$phi:$n")
    done
done < <(distinct phi)
title_of() { # phi:n -> a legend entry
    if [ "$NS" -gt 1 ]; then echo "${1%%:*}, N=${1##*:}"; else echo "${1%%:*}"; fi
}
NLIST=$(distinct n | tr '\n' ' ' | sed 's/ $//; s/ /, /g')
# half the box side: the largest separation C_v(x) reaches (it depends on N and phi)
LHALF=$(distinct L | awk '{ v[NR] = $1 / 2 } END { if (v[1] == v[NR]) printf "%.1f", v[1]; else printf "%.1f-%.1f", v[1], v[NR] }')
LHALF_MIN=$(distinct L | awk 'NR == 1 { printf "%.3f", $1 / 2 }')

# ---- Fig. 1 and 2: flow curves, viscosity
FILES=()
TITLES=()
for g in "${GROUPS_[@]}"; do
    phi=${g%%:*}
    n=${g##*:}
    f=$FD/flow-phi$phi-n$n.tsv
    {
        printf 'rate\tsigma\tsigma_err\teta\teta_err\tmu_eff\tmu_eff_err\tp\tp_err\teta_diss\teta_diss_err\n'
        select_rows rate,sigma,sigma_err,eta,eta_err,mu_eff,mu_eff_err,p,p_err,eta_diss,eta_diss_err "phi == $phi && n == $n"
    } > "$f"
    FILES+=("$f")
    TITLES+=("$(title_of "$g")")
done
# grouplot ARRAY USING STYLE [notitle]: the plot clauses of one curve per group (phi, N), from
# the files in the array named ARRAY (one per group, in the order of TITLES), each titled by
# its group unless notitle.
grouplot() {
    local -n gp_files=$1
    local i s="" t
    for i in "${!gp_files[@]}"; do
        t="title '${TITLES[$i]}'"
        [ -z "${4:-}" ] || t=notitle
        s+="${s:+, \\
    }'${gp_files[$i]}' skip 1 using $2 with $3 lt $((i + 1)) $t"
    done
    printf '%s\n' "$s"
}
cat > "$FD/fig1.gp" << EOF
# Fig. 1: flow curves sigma(gdot) of $DIR (gnuplot $FD/fig1.gp)
$(term 1300 560)
set output '$FIGDIR/$PREFIX-fig1-flow.png'
$STYLE
set multiplot layout 1,2 title "Fig. 1  flow curves  ($PREFIX campaign, N = $NLIST)"
$LOGX; $LOGY
set key bottom right title '{/Symbol f}'   # the low rates' stresses fill the top left
set xlabel 'shear rate {/Symbol g}dot'
set ylabel 'shear stress {/Symbol s}'
plot $(grouplot FILES 1:2:3 'yerrorlines pt 7 ps 0.9')
unset logscale y; set format y '%g'
set key bottom right title '{/Symbol f}'
set ylabel 'effective friction {/Symbol s}/p'
set yrange [0:*]
plot $(grouplot FILES 1:6:7 'yerrorlines pt 7 ps 0.9'), 0.3 with lines dt 2 lc rgb '#444444' title 'paper: 0.3'
unset multiplot
EOF
cat > "$FD/fig2.gp" << EOF
# Fig. 2: viscosity against stress of $DIR (gnuplot $FD/fig2.gp)
$(term 800 600)
set output '$FIGDIR/$PREFIX-fig2-viscosity.png'
$STYLE
set title "Fig. 2  viscosity against stress  ($PREFIX campaign, N = $NLIST)"
$LOGX; $LOGY
set key top left title '{/Symbol f}'
set xlabel 'shear stress {/Symbol s}'
set ylabel 'viscosity {/Symbol h} = {/Symbol s}/{/Symbol g}dot'
plot $(grouplot FILES 2:4:3:5 'xyerrorlines pt 7 ps 0.9')
EOF

# ---- Fig. 3: stress distributions at one rate
if [ -z "$HIST_RATE" ]; then
    # the lowest rate with a distribution at two or more phi (else the lowest with one)
    HIST_RATE=$(for pd in "$DIR"/points/*/; do
        [[ -f $pd/hist-log.tsv && -f $pd/done ]] || continue
        awk -F'\t' -v id="$(basename "$pd")" 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
            $h["id"] == id { print $h["rate"] }' "$RES"
    done | sort -g | uniq -c | awk '{ if ($1 >= 2 && best == "") best = $2; if (any == "") any = $2 }
        END { print (best != "") ? best : any }')
fi
HFILES=()
HTITLES=()
SER=
SERT=
bestbc=-1
if [ -n "$HIST_RATE" ]; then
    while IFS=$'\t' read -r id phi n bc bimodal; do
        f=$DIR/points/$id/hist-log.tsv
        [ -f "$f" ] || continue
        out=$FD/hist-phi$phi-n$n.tsv
        # P(ln sigma) = sigma P(sigma): the density per unit ln sigma (log bins)
        awk -F'\t' -v OFS='\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; print "sigma", "P_ln", "err"; next }
            { print $h["centre"], $h["density"] * $h["centre"], $h["err"] * $h["centre"] }' "$f" > "$out"
        HFILES+=("$out")
        t=$(title_of "$phi:$n")
        [ "$bimodal" != 1 ] || t="$t (bimodal)"
        HTITLES+=("$t, BC=$(printf '%.2f' "$bc")")
        if [ -f "$DIR/points/$id/series.tsv" ]; then
            if { [ -n "$SERIES_PHI" ] && same "$phi" "$SERIES_PHI"; } ||
                { [ -z "$SERIES_PHI" ] && awk -v a="$bc" -v b="$bestbc" 'BEGIN { exit !(a > b) }'; }; then
                bestbc=$bc
                SER=$DIR/points/$id/series.tsv
                SERT=$(title_of "$phi:$n")
            fi
        fi
    done < <(select_rows id,phi,n,bc,bimodal "rate >= $HIST_RATE * (1 - 1e-6) && rate <= $HIST_RATE * (1 + 1e-6)")
fi
if [ ${#HFILES[@]} -gt 0 ]; then
    hplot=""
    for i in "${!HFILES[@]}"; do
        hplot+="${hplot:+, \\
    }'${HFILES[$i]}' skip 1 using 1:2 with histeps lw 2 lt $((i + 1)) title '${HTITLES[$i]}'"
    done
    {
        echo "# Fig. 3: stress distributions at gdot = $HIST_RATE of $DIR (gnuplot $FD/fig3.gp)"
        term 1300 560
        echo "set output '$FIGDIR/$PREFIX-fig3-distribution.png'"
        echo "$STYLE"
        echo "set multiplot title \"Fig. 3  distribution of the shear stress at {/Symbol g}dot = $(awk -v r="$HIST_RATE" 'BEGIN { printf "%.3g", r }')  ($PREFIX campaign, N = $NLIST)\""
        echo "set origin 0,0; set size 0.6,0.94"
        echo "$LOGX"
        echo "set key top left title '{/Symbol f}' font ',10'"
        printf '%s\n' "set xlabel 'shear stress {/Symbol s} (log bins; samples {/Symbol \\243} 0 left out)'"
        echo "set ylabel 'P(ln {/Symbol s})'"
        echo "set yrange [0:*]"
        echo "plot $hplot"
        if [ -n "$SER" ]; then
            echo "set origin 0.6,0; set size 0.4,0.94"
            echo "unset logscale; set format x '%g'; set format y '%.1te%T'; unset key"
            echo "set title \"the paper's inset: stress against strain, {/Symbol f} = $SERT\" font ',11'"
            echo "set xlabel 'strain {/Symbol g}'; set ylabel 'shear stress {/Symbol s}' offset 1,0"
            echo "set yrange [*:*]"
            echo "plot '$SER' skip 1 using 3:5 with lines lc rgb '#444444' lw 0.8"
        fi
        echo "unset multiplot"
    } > "$FD/fig3.gp"
else
    say "no stress distributions (observe=hist): no Fig. 3"
fi

# ---- Fig. 4: C_v(x) at one phi for several rates
if [ -z "$CORR_PHI" ]; then
    CORR_PHI=$(for pd in "$DIR"/points/*/; do
        [[ -f $pd/corr.tsv && -f $pd/done ]] || continue
        grep -qxF "$(basename "$pd")" <<< "$SELECTED" || continue
        grep -v '^#' "$pd/point.txt" | head -n 1 | tr ' ' '\n' | sed -n 's/^phi=//p'
    done | sort -g | uniq -c | sort -k1,1nr -k2,2g | awk 'NR == 1 { print $2 }')
fi
CFILES=()
CTITLES=()
if [ -n "$CORR_PHI" ]; then
    while IFS=$'\t' read -r id rate n xi _ fit; do
        f=$DIR/points/$id/corr.tsv
        [ -f "$f" ] || continue
        out=$FD/corr-rate$rate-n$n.tsv
        awk -F'\t' -v OFS='\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; print "x", "C", "err"; next }
            $h["err"] >= 0 { print $h["x"], $h["C"], $h["err"] }' "$f" > "$out"
        CFILES+=("$out")
        t="$(printf '%.3g' "$rate")"
        [ "$NS" -le 1 ] || t="$t, N=$n"
        [ "$fit" != 1 ] || t="$t ({/Symbol x}=$(printf '%.2g' "$xi"))"
        CTITLES+=("$t")
    done < <(select_rows id,rate,n,xi,xi_err,xi_fit "phi == $CORR_PHI")
fi
if [ ${#CFILES[@]} -gt 0 ]; then
    cplot=""
    for i in "${!CFILES[@]}"; do
        cplot+="${cplot:+, \\
    }'${CFILES[$i]}' skip 1 using 1:2 with lines lw 1.5 lt $((i + 1)) title '${CTITLES[$i]}'"
    done
    cat > "$FD/fig4.gp" << EOF
# Fig. 4: velocity correlation at phi = $CORR_PHI of $DIR (gnuplot $FD/fig4.gp)
$(term 1300 560)
set output '$FIGDIR/$PREFIX-fig4-corr.png'
$STYLE
set multiplot layout 1,2 title "Fig. 4  velocity correlation C_v(x) = <v_y(x) v_y(0)> along the flow, {/Symbol f} = $CORR_PHI  ($PREFIX campaign)"
set key top right title '{/Symbol g}dot' font ',10'
set xlabel 'x (particle diameters)'
set ylabel 'C_v(x)'
plot $cplot, 0 with lines lc rgb '#888888' notitle
$LOGY
set yrange [5e-3:1.2]
set xrange [0:$(awk -v l="$LHALF_MIN" 'BEGIN { printf "%.1f", l / 2 }')]
set ylabel 'C_v(x)  (log scale, x < L/4; negative values not shown)'
plot $cplot
unset multiplot
EOF
else
    say "no velocity correlations (observe=corr): no Fig. 4"
fi

# ---- Fig. 5: xi(gdot) per phi, and the minimum of C_v
XFILES=()
for g in "${GROUPS_[@]}"; do
    phi=${g%%:*}
    n=${g##*:}
    f=$FD/xi-phi$phi-n$n.tsv
    {
        printf 'rate\txi\txi_err\tx_min\tx_zero\txi_int\txi_int_err\n'
        select_rows rate,xi,xi_err,x_min,xi_fit,x_zero,xi_int,xi_int_err "phi == $phi && n == $n" |
            awk -F'\t' -v OFS='\t' '{ if ($5 != 1) $2 = $3 = "nan"; print $1, $2, $3, $4, $6, $7, $8 }'
    } > "$f"
    XFILES+=("$f")
done
cat > "$FD/fig5.gp" << EOF
# Fig. 5: correlation length against rate of $DIR (gnuplot $FD/fig5.gp)
$(term 1500 520)
set output '$FIGDIR/$PREFIX-fig5-xi.png'
$STYLE
set multiplot layout 1,3 title "Fig. 5  lengths of the velocity correlation against the shear rate  ($PREFIX campaign, N = $NLIST, L/2 = $LHALF)"
$LOGX
set key top right title '{/Symbol f}' font ',10'
set xlabel 'shear rate {/Symbol g}dot'
set ylabel '{/Symbol x} from the fit A e^{-x/a} + B e^{-x/{/Symbol x}}'
set yrange [0:*]
set title "{/Symbol x} (the paper's length), where the fit converged" font ',11'
$(if finite xi "${XFILES[@]}"; then echo "plot $(grouplot XFILES 1:2:3 'yerrorlines pt 7 ps 0.9')"
  else empty_panel "no fit of {/Symbol x} converged" "$XR"; fi)
set title 'integral length {/Symbol x}_{int}: C_v integrated up to its first zero x_0 (dashed)' font ',11'
set ylabel '{/Symbol x}_{int}, x_0'
$(if finite xi_int "${XFILES[@]}"; then echo "plot $(grouplot XFILES 1:6:7 'yerrorlines pt 7 ps 0.9'), $(grouplot XFILES 1:5 'lines dt 2' notitle)"
  elif finite x_zero "${XFILES[@]}"; then echo "plot $(grouplot XFILES 1:5 'linespoints pt 7 ps 0.9')"
  else empty_panel "no integral length (C_v never sampled)" "$XR"; fi)
set title 'minimum of C_v(x) (Olsson-Teitel); dashed: the smallest L/2' font ',11'
set ylabel 'x_{min}: position of the minimum of C_v(x)'
unset key
set yrange [0:$(awk -v l="$LHALF_MIN" 'BEGIN { printf "%.1f", 1.1 * l }')]
$(if finite x_min "${XFILES[@]}"; then echo "plot $(grouplot XFILES 1:4 'linespoints pt 7 ps 0.9'), $LHALF_MIN with lines dt 2 lc rgb '#444444' notitle"
  else empty_panel "C_v(x) has no interior minimum" "$XR"; fi)
unset multiplot
EOF

# ---- Fig. 6: viscous dissipation against xi^2; eta from the stress and from dissipation
DFILES=()
for g in "${GROUPS_[@]}"; do
    phi=${g%%:*}
    n=${g##*:}
    f=$FD/diss-phi$phi-n$n.tsv
    {
        printf 'rate\txi2\txi2_err\tgamma_n\tgamma_n_err\teta\teta_err\teta_diss\teta_diss_err\tx02\txi_int2\txi_int2_err\n'
        select_rows rate,xi,xi_err,xi_fit,gamma_n,gamma_n_err,eta,eta_err,eta_diss,eta_diss_err,x_zero,xi_int,xi_int_err "phi == $phi && n == $n" |
            awk -F'\t' -v OFS='\t' '{ if ($4 == 1) { x2 = $2 * $2; x2e = 2 * $2 * $3 } else x2 = x2e = "nan"
                x0 = ($11 == "nan") ? "nan" : $11 * $11
                if ($12 == "nan" || $12 == "") i2 = i2e = "nan"; else { i2 = $12 * $12; i2e = ($13 == "nan") ? "nan" : 2 * $12 * $13 }
                print $1, x2, x2e, $5, $6, $7, $8, $9, $10, x0, i2, i2e }'
    } > "$f"
    DFILES+=("$f")
done
cat > "$FD/fig6.gp" << EOF
# Fig. 6: dissipation of $DIR (gnuplot $FD/fig6.gp)
$(term 1600 540)
set output '$FIGDIR/$PREFIX-fig6-dissipation.png'
$STYLE
set multiplot layout 1,3 title "Fig. 6  viscous dissipation, correlation length and the two viscosities  ($PREFIX campaign, N = $NLIST)"
set key top left title '{/Symbol f}' font ',10'
$LOGX; $LOGY
set xlabel '{/Symbol x}^2 (fit converged)'
set ylabel '{/Symbol G}/(N {/Symbol g}dot^2) = {/Symbol z}<{/Symbol d}v^2>/{/Symbol g}dot^2'
set title "the paper's main panel" font ',11'
$(if finite xi2 "${DFILES[@]}" && finite gamma_n "${DFILES[@]}"; then
    echo "plot $(grouplot DFILES 2:4:3:5 'xyerrorbars pt 7 ps 1'), x with lines dt 2 lc rgb '#444444' title 'prefactor 1'"
  else empty_panel "no fit of {/Symbol x} converged" "[0.1:100]" "[0.1:100]"; fi)
set xlabel '{/Symbol x}_{int}^2 (integral of C_v up to its first zero)'
set title 'the same against the integral length, at every point' font ',11'
$(if finite xi_int2 "${DFILES[@]}" && finite gamma_n "${DFILES[@]}"; then
    echo "plot $(grouplot DFILES 11:4:12:5 'xyerrorbars pt 7 ps 1'), x with lines dt 2 lc rgb '#444444' title 'prefactor 1'"
  elif finite x02 "${DFILES[@]}" && finite gamma_n "${DFILES[@]}"; then
    echo "plot $(grouplot DFILES 10:4:5 'yerrorbars pt 7 ps 1'), x with lines dt 2 lc rgb '#444444' title 'prefactor 1 (x_0^2: no xi_int in these results)'"
  else empty_panel "no length of C_v" "[0.1:100]" "[0.1:100]"; fi)
set xlabel 'shear rate {/Symbol g}dot'
set ylabel 'viscosity'
set title "the paper's inset: lines {/Symbol h} = {/Symbol s}/{/Symbol g}dot, symbols {/Symbol h}_v = {/Symbol G}/(L^2{/Symbol g}dot^2)" font ',11'
unset key
plot $(grouplot DFILES 1:6 'lines lw 1.5' notitle), \\
     $(grouplot DFILES 1:8:9 'yerrorbars pt 7 ps 0.9')
unset multiplot
EOF

# ---- make them
for k in 1 2 3 4 5 6; do
    [ -f "$FD/fig$k.gp" ] || continue
    gnuplot "$FD/fig$k.gp" 2> "$FD/fig$k.log" || { cat "$FD/fig$k.log" >&2; die "gnuplot failed on $FD/fig$k.gp"; }
    png=$(sed -n "s/^set output '\(.*\)'$/\1/p" "$FD/fig$k.gp")
    echo "$png"
done
