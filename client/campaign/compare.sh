#!/usr/bin/env bash
# compare.sh: a comparison of two campaigns that differ in N (or in dt, or in the model:
# two parts of one campaign with --only-a/--only-b): sigma, p and mu_eff = sigma/p point by
# point, and the flow curves of both in one figure (gnuplot).
#
# usage: compare.sh DIR_A DIR_B [--figdir FIGDIR] [--name NAME] [--phis PHI,PHI,...]
#                   [--n N] [--only-a REGEX] [--only-b REGEX]
#                   [--label-a TEXT] [--label-b TEXT]
#
# Reads DIR_A/results.tsv and DIR_B/results.tsv (collect.sh DIR writes them) and joins
# their points on (phi, rate): phi by value (0.80 = 0.8), the rate by the point's nominal
# rate, the one in its id (phi0.80_rate1e-3_n1000_seed1; the rate column is the measured
# mean rate), only at the area fractions of --phis when it is given.  Each campaign must
# have one point per (phi, rate) there (one N, one seed; --n N keeps only the points with
# n = N in both, for campaigns that hold several sizes, or that differ in dt instead;
# --only-a and --only-b keep the points of A or B whose id matches the extended regular
# expression, so that two parts of one campaign compare: DIR DIR --only-a 'dt0\.19$'
# --only-b 'presetlammps2013').  For each matched point it gives
#   phi rate N_A N_B, then for Q = sigma, p, mu_eff (rheod's sigma/p and its error):
#   Q_A Q_A_err Q_B Q_B_err   the two values, each with one standard error
#   Q_rel                     (Q_B - Q_A) / Q_A
#   Q_z                       (Q_B - Q_A) / sqrt(Q_A_err^2 + Q_B_err^2): the difference in
#                             units of its standard error (the errors are rheod's block
#                             averages, lower bounds where a window is not reliable)
# as aligned tables on stdout (one per quantity) and as DIR_B/compare-NAME.tsv (one row per
# point, tab-separated, header; nan where a value or an error is missing), and draws
# FIGDIR/NAME.png (default FIGDIR: docs/reproduction of this source tree; installed:
# figures/ here; NAME: finite-size): sigma(gdot) log-log on the left, mu_eff(gdot) on the right, against the measured
# rate, every point of both campaigns at the compared phi; one colour per phi, filled
# symbols and lines for A, open symbols (dashed) for B; its title names them by --label-a
# and --label-b (default: the directories' names, "(part A)" and "(part B)" added under
# --only-a and --only-b), with their N, and says "finite size" when the N differ.  Its data and gnuplot script stay
# in DIR_B/figdata/compare-NAME.dat and .gp (gnuplot DIR_B/figdata/compare-NAME.gp remakes
# it).  Without gnuplot the tables are still written, and the figure is not (a warning).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

A=
B=
FIGDIR=$CAMPAIGN_FIG_DIR
NAME=finite-size
PHIS=
NSEL=
ONLY_A=
ONLY_B=
LABEL_A=
LABEL_B=
USAGE="usage: compare.sh DIR_A DIR_B [--figdir FIGDIR] [--name NAME] [--phis PHI,PHI,...] [--n N] [--only-a REGEX] [--only-b REGEX] [--label-a TEXT] [--label-b TEXT]"
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --figdir | --name | --phis | --n | --only-a | --only-b | --label-a | --label-b)
        [[ $# -ge 2 && $2 != --* ]] || die "$1 needs a value"
        case $1 in
        --figdir) FIGDIR=$2 ;;
        --name) NAME=$2 ;;
        --phis) PHIS=$2 ;;
        --n) NSEL=$2 ;;
        --only-a) ONLY_A=$2 ;;
        --only-b) ONLY_B=$2 ;;
        --label-a) LABEL_A=$2 ;;
        --label-b) LABEL_B=$2 ;;
        esac
        shift 2
        ;;
    -*) die "unknown option $1 (--help for usage)" ;;
    *)
        if [ -z "$A" ]; then A=$1; elif [ -z "$B" ]; then B=$1; else die "two campaign directories, not more ($1)"; fi
        shift
        ;;
    esac
done
[[ -n $A && -n $B ]] || die "$USAGE (--help for more)"
[[ $NAME =~ ^[A-Za-z0-9._-]+$ ]] || die "--name: letters, digits, '.', '_' and '-' only, not '$NAME'"
[ -z "$FIGDIR" ] && die "--figdir: empty"
NUM='[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?'
[ -z "$NSEL" ] || [[ $NSEL =~ ^[1-9][0-9]*$ ]] || die "--n: a number of disks, not '$NSEL'"
[ -z "$PHIS" ] || [[ $PHIS =~ ^$NUM(,$NUM)*$ ]] || die "--phis: area fractions separated by commas (0.79,0.80), not '$PHIS'"
[ -z "$ONLY_A" ] || require_ere --only-a "$ONLY_A"
[ -z "$ONLY_B" ] || require_ere --only-b "$ONLY_B"
# the labels go into a gnuplot string: no quote, backslash or backquote (gnuplot would
# substitute a command between backquotes), nothing unprintable
for l in "$LABEL_A" "$LABEL_B"; do
    [[ $l != *[\"\`\\]* && $l != *[^[:print:]]* ]] || die "--label-a/--label-b: printable text without \", \\ or \`, not '$l'"
done
for d in "$A" "$B"; do
    [ -d "$d" ] || die "no directory $d"
    [ -f "$d/results.tsv" ] || die "$d/results.tsv is missing: run $CAMPAIGN_LIB_DIR/collect.sh $d first"
    [ "$(wc -l < "$d/results.tsv")" -gt 1 ] || die "$d/results.tsv has no finished point"
done
A=$(cd "$A" && pwd)
B=$(cd "$B" && pwd)
LABEL_A=${LABEL_A:-$(basename "$A")${ONLY_A:+ (part A)}}
LABEL_B=${LABEL_B:-$(basename "$B")${ONLY_B:+ (part B)}}
FD=$B/figdata
OUT_TSV=$B/compare-$NAME.tsv
DAT=$FD/compare-$NAME.dat
GP=$FD/compare-$NAME.gp
work=$(mktemp -d "${TMPDIR:-/tmp}/compare.XXXXXX")
trap 'rm -rf "$work"' EXIT

# ---- the selected points of both campaigns, one line each:
# side phikey ratekey phi nominal_rate n rate sigma sigma_err p p_err mu_eff mu_eff_err id
for side in A B; do
    if [ $side = A ]; then d=$A re=$ONLY_A; else d=$B re=$ONLY_B; fi
    # the regex through the environment: awk -v would take its backslashes as escapes
    RE=$re awk -F'\t' -v OFS='\t' -v side=$side -v phis="$PHIS" -v nsel="$NSEL" "$CAMPAIGN_AWK"'
    BEGIN { re = ENVIRON["RE"]; np = split(phis, P, ","); for (i = 1; i <= np; i++) want[key(P[i])] = 1 }
    NR == 1 {
        if (!header("id phi rate n sigma sigma_err p p_err mu_eff mu_eff_err", "compare.sh")) { bad = 1; exit 1 }
        next
    }
    {
        id = $h["id"]; phi = $h["phi"]; rate = $h["rate"]
        if (!isnum(phi)) next
        if (np && !(key(phi) in want)) next
        if (nsel != "" && $h["n"] + 0 != nsel + 0) next
        if (re != "" && id !~ re) next
        nom = nominal_rate(id, rate)
        print side, key(phi), key(nom), phi, nom, $h["n"], rate, $h["sigma"], $h["sigma_err"], \
            $h["p"], $h["p_err"], $h["mu_eff"], $h["mu_eff_err"], id
    }
    END { if (bad) exit 1 }' "$d/results.tsv" >> "$work/points" || exit 1
done
[ -s "$work/points" ] || die "no point at phi = $PHIS in either campaign"

# ---- the join: one row per (phi, rate) of both; a (phi, rate) twice in one campaign is an error
awk -F'\t' -v OFS='\t' -v dirA="$A" -v dirB="$B" "$CAMPAIGN_AWK"'
function g(v) { return isnum(v) ? sprintf("%.6g", v) : "nan" }
function rel(a, b) { return (isnum(a) && isnum(b) && a + 0 != 0) ? sprintf("%.6g", (b - a) / a) : "nan" }
function z(a, ea, b, eb) {
    if (!(isnum(a) && isnum(b) && isnum(ea) && isnum(eb)) || ea * ea + eb * eb <= 0) return "nan"
    return sprintf("%.4g", (b - a) / sqrt(ea * ea + eb * eb))
}
{
    k = $2 SUBSEP $3
    if ((($1, k) in row)) {
        split(row[$1, k], o, "\t")
        printf "compare.sh: %s has two points at phi = %s, rate = %s (%s, %s): compare.sh needs one per phi and rate\n", \
            ($1 == "A" ? dirA : dirB), $4, $5, o[14], $14 > "/dev/stderr"
        bad = 1; exit 1
    }
    row[$1, k] = $0
    if ($1 == "A") keys[++nk] = k
}
END {
    if (bad) exit 1
    for (i = 1; i <= nk; i++) {
        k = keys[i]
        if (!(("B", k) in row)) continue
        split(row["A", k], a, "\t"); split(row["B", k], b, "\t")
        line = a[4] OFS a[5] OFS a[6] OFS b[6]
        for (q = 8; q <= 12; q += 2)
            line = line OFS g(a[q]) OFS g(a[q + 1]) OFS g(b[q]) OFS g(b[q + 1]) OFS rel(a[q], b[q]) OFS z(a[q], a[q + 1], b[q], b[q + 1])
        print a[2], a[3], line OFS a[14] OFS b[14]
    }
}' "$work/points" > "$work/joined" || exit 1
[ -s "$work/joined" ] || die "no point of $A has a partner in $B (same phi and nominal rate${PHIS:+, phi in $PHIS})"
if [ -n "$PHIS" ]; then
    for phi in ${PHIS//,/ }; do
        awk -F'\t' -v p="$phi" '$1 == sprintf("%.6g", p + 0) { f = 1 } END { exit !f }' "$work/joined" ||
            say "phi = $phi: no point in both campaigns"
    done
fi
{
    printf 'phi\trate\tN_A\tN_B'
    for q in sigma p mu_eff; do printf '\t%s_A\t%s_A_err\t%s_B\t%s_B_err\t%s_rel\t%s_z' $q $q $q $q $q $q; done
    printf '\tid_A\tid_B\n'
    sort -t $'\t' -k1,1g -k2,2g "$work/joined" | cut -f 3-
} > "$OUT_TSV"
NA=$(tail -n +2 "$OUT_TSV" | cut -f 3 | sort -u -n | tr '\n' ' ' | sed 's/ $//; s/ /, /g')
NB=$(tail -n +2 "$OUT_TSV" | cut -f 4 | sort -u -n | tr '\n' ' ' | sed 's/ $//; s/ /, /g')
[ "$NA" != "$NB" ] || say "both campaigns are at N = $NA: the differences are not finite-size effects"

# ---- the tables on stdout: one per quantity, columns aligned
awk -F'\t' -v dirA="$A" -v dirB="$B" -v na="$NA" -v nb="$NB" "$CAMPAIGN_AWK"'
function f(fmt, v) { return isnum(v) ? sprintf(fmt, v) : "nan" }
function pad(s, w, right) { while (length(s) < w) s = right ? " " s : s " "; return s }
NR == 1 { next }
{ m++; for (i = 1; i <= NF; i++) T[m, i] = $i }
END {
    printf "A = %s (N = %s)\nB = %s (N = %s)\n%d points at the same phi and rate\n", dirA, na, dirB, nb, m
    nq = split("sigma p mu_eff", Q, " ")
    split("shear stress sigma|pressure p|effective friction mu_eff = sigma/p", QT, "|")
    split("%.3e %.3e %.4f", FV, " "); split("%.1e %.1e %.4f", FE, " ")
    for (q = 1; q <= nq; q++) {
        c = 5 + 6 * (q - 1)
        # cells of this table: header row 0, then one row per point
        split("phi|rate|N_A|" Q[q] "_A|+- err|N_B|" Q[q] "_B|+- err|(B-A)/A|(B-A)/err", H, "|")
        al = "llrrlrrlrr"
        for (j = 1; j <= 10; j++) { C[0, j] = H[j]; w[j] = length(H[j]) }
        s = zs = ns = nz = 0
        for (r = 1; r <= m; r++) {
            C[r, 1] = T[r, 1]; C[r, 2] = T[r, 2]; C[r, 3] = T[r, 3]; C[r, 6] = T[r, 4]
            C[r, 4] = f(FV[q], T[r, c]); C[r, 5] = "+- " f(FE[q], T[r, c + 1])
            C[r, 7] = f(FV[q], T[r, c + 2]); C[r, 8] = "+- " f(FE[q], T[r, c + 3])
            C[r, 9] = isnum(T[r, c + 4]) ? sprintf("%+.2f%%", 100 * T[r, c + 4]) : "nan"
            C[r, 10] = f("%+.2f", T[r, c + 5])
            if (isnum(T[r, c + 4])) { s += T[r, c + 4]; ns++ }
            if (isnum(T[r, c + 5])) { zs += T[r, c + 5] * T[r, c + 5]; nz++ }
            for (j = 1; j <= 10; j++) if (length(C[r, j]) > w[j]) w[j] = length(C[r, j])
        }
        printf "\n%s\n", QT[q]
        for (r = 0; r <= m; r++) {
            line = ""
            for (j = 1; j <= 10; j++) line = line (j > 1 ? "  " : "") pad(C[r, j], w[j], substr(al, j, 1) == "r")
            sub(/ +$/, "", line)
            print line
        }
        if (ns) printf "mean (B-A)/A = %+.2f%% over %d points", 100 * s / ns, ns
        if (nz) printf "; mean ((B-A)/err)^2 = %.3g over %d", zs / nz, nz
        if (ns || nz) printf "\n"
    }
}' "$OUT_TSV"

# ---- the figure: every point of both campaigns at the compared phi, one block per (phi, side, N)
HAVE_GNUPLOT=0
command -v gnuplot > /dev/null 2>&1 && HAVE_GNUPLOT=1
mkdir -p "$FD"
if [ $HAVE_GNUPLOT = 1 ]; then
    mkdir -p "$FIGDIR"
    FIGDIR=$(cd "$FIGDIR" && pwd)
fi
PNG=$FIGDIR/$NAME.png
cut -f 1 "$work/joined" | sort -u > "$work/phis"
sort -t $'\t' -k2,2g -k1,1 -k6,6n -k7,7g "$work/points" |
    awk -F'\t' -v OFS='\t' -v dat="$DAT" -v dirA="$A" -v dirB="$B" '
    NR == FNR { keep[$1] = ++np; next }
    !($2 in keep) { next }
    {
        b = $1 SUBSEP $2 SUBSEP $6
        if (b != last) {
            if (nb++) printf "\n\n" > dat
            if (!($2 in phi)) phi[$2] = $4   # the legend writes phi as A does (A sorts first)
            printf "# %s phi=%s N=%s: %s\n# rate\tsigma\tsigma_err\tmu_eff\tmu_eff_err\tp\tp_err\tnominal_rate\tid\n", \
                $1, $4, $6, ($1 == "A" ? dirA : dirB) > dat
            print nb - 1, keep[$2], $1, phi[$2], $6   # the block list: index, colour, side, phi, N
            last = b
        }
        print $7, $8, $9, $12, $13, $10, $11, $5, $14 > dat
    }' "$work/phis" - > "$work/blocks"
RMIN=$(awk -F'\t' '{ print $7 }' "$work/points" | sort -g | head -n 1)
RMAX=$(awk -F'\t' '{ print $7 }' "$work/points" | sort -g | tail -n 1)
XR="[$(awk -v a="$RMIN" 'BEGIN { print a / 2 }'):$(awk -v a="$RMAX" 'BEGIN { print a * 2 }')]"

if [ $HAVE_GNUPLOT = 1 ] && gnuplot -e 'set terminal' 2>&1 | grep -q pngcairo; then
    TERM_LINE="set terminal pngcairo size 1300,560 font 'sans,11' linewidth 1.3"
else
    TERM_LINE="set terminal png size 1300,560"
fi
# plotlist Y YERR: both campaigns per phi; A filled symbols and lines, B open symbols and dashes
FILLED=(7 5 9 11 13)
OPEN=(6 4 8 10 12)
plotlist() {
    local s="" idx lt side phi n k
    while read -r idx lt side phi n; do
        k=$(((lt - 1) % 5))
        if [ "$side" = A ]; then
            s+="${s:+, \\
    }'$DAT' index $idx using 1:$1:$2 with yerrorlines lt $lt pt ${FILLED[$k]} ps 1 title '{/Symbol f}=$phi N=$n'"
        else
            s+="${s:+, \\
    }'$DAT' index $idx using 1:$1:$2 with yerrorbars lt $lt pt ${OPEN[$k]} ps 1.4 title '{/Symbol f}=$phi N=$n', \\
    '$DAT' index $idx using 1:$1 with lines lt $lt dt 2 notitle"
        fi
    done < "$work/blocks"
    printf '%s\n' "$s"
}
cat > "$GP" << EOF
# compare.sh: $A (N = $NA) against $B (N = $NB) (gnuplot $GP)
$TERM_LINE
set output '$PNG'
set linetype 1 lc rgb '#1f77b4'
set linetype 2 lc rgb '#ff7f0e'
set linetype 3 lc rgb '#2ca02c'
set linetype 4 lc rgb '#d62728'
set linetype 5 lc rgb '#9467bd'
set linetype 6 lc rgb '#8c564b'
set linetype 7 lc rgb '#e377c2'
set linetype 8 lc rgb '#7f7f7f'
set linetype 9 lc rgb '#bcbd22'
set linetype 10 lc rgb '#17becf'
set linetype cycle 10
set grid back lc rgb '#dddddd'
set key box opaque samplen 2 spacing 1.1 font ',10'
set multiplot layout 1,2 title "$([ "$NA" = "$NB" ] || echo "finite size: ")$LABEL_A (N = $NA, filled) against $LABEL_B (N = $NB, open)" noenhanced
set logscale x; set format x '10^{%T}'
set xrange $XR
set logscale y; set format y '10^{%T}'
set key top left Left reverse
set xlabel 'shear rate {/Symbol g}dot'
set ylabel 'shear stress {/Symbol s}'
plot $(plotlist 2 3)
unset logscale y; set format y '%g'
set yrange [0:*]
set key bottom right Left reverse
set ylabel 'effective friction {/Symbol m}_{eff} = {/Symbol s}/p'
plot $(plotlist 4 5)
unset multiplot
EOF
echo
echo "table: $OUT_TSV"
if [ $HAVE_GNUPLOT = 1 ]; then
    gnuplot "$GP" 2> "$FD/compare-$NAME.log" || { cat "$FD/compare-$NAME.log" >&2; die "gnuplot failed on $GP"; }
    echo "figure: $PNG"
else
    say "gnuplot is not installed (apt-get install gnuplot-nox): no figure; its data and script are $DAT, $GP"
fi
