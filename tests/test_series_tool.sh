#!/usr/bin/env bash
# rheod-series switches: the switching analysis of a stress series after the fact.
#   - a telegraph series whose switches are known exactly: their count, the dwell strains
#     and the fractions; --auto puts the thresholds at the two levels and counts the same;
#   - a live daemon: its stress streamed at every step with the detector armed; the tool
#     fed the streamed table with the same thresholds gives the daemon's own get-switches;
#   - bad input: a missing column, a malformed row, thresholds out of order;
#   - client/campaign/switching.sh over a campaign directory of such series.
#
# usage: test_series_tool.sh BINDIR
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_series_tool "$1"
TOOL=$DL_BIN/rheod-series
T=$DL_TMP

# col NAME FILE: the value of column NAME in the first data row of a table
col() { awk -F'\t' -v c="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next } k { print $k; exit }' "$2"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }

# ---- a telegraph: 1e-4 for 100 rows, 1e-3 for 50, ... (8 cycles), a little noise; the
# strain grows by 0.001 a row, so a fluid dwell is 0.1 of strain, a solid one 0.05
awk 'BEGIN { srand(3); print "step\ttime\tstrain\tgdot\tsxy"
    for (c = 0; c < 8; c++) for (j = 0; j < 150; j++) {
        i++; v = (j < 100 ? 1e-4 : 1e-3) * (1 + 0.05 * (rand() - 0.5))
        printf "%d\t%.6f\t%.6f\t0.001\t%.8g\n", i, i, i * 0.001, v } }' > "$T/tele.tsv"
"$TOOL" switches "$T/tele.tsv" --low 2e-4 --high 5e-4 --events "$T/ev.tsv" > "$T/out" 2> "$T/err"
dl_check "telegraph: runs (exit $?)" test -s "$T/out"
dl_check "telegraph: 15 switches (8 to solid, 7 to fluid; the first state is not one)" \
    test "$(col switches "$T/out") $(col to_solid "$T/out") $(col to_fluid "$T/out")" = "15 8 7"
dl_check "telegraph: 7 complete solid dwells of 0.05 strain, 7 fluid ones of 0.1" \
    bash -c "[ $(col n_solid "$T/out") = 7 ] && [ $(col n_fluid "$T/out") = 7 ] &&
        $(declare -f near); near $(col dwell_strain_solid "$T/out") 0.05 1e-9 && near $(col dwell_strain_fluid "$T/out") 0.1 1e-9"
dl_check "telegraph: the events file has a row per switch" test "$(tail -n +2 "$T/ev.tsv" | grep -c .)" = 15
"$TOOL" switches "$T/tele.tsv" --auto > "$T/auto"
dl_check "telegraph --auto: bimodal, thresholds near the two levels, the same 15 switches" \
    bash -c "[ $(col bimodal "$T/auto") = 1 ] && [ $(col switches "$T/auto") = 15 ] &&
        $(declare -f near); near $(col low "$T/auto") 1e-4 1e-5 && near $(col high "$T/auto") 1e-3 1e-4"
awk 'BEGIN { srand(5); print "step\ttime\tstrain\tsxy"
    for (i = 1; i <= 2000; i++) { g = sqrt(-2 * log(1 - rand())) * cos(6.283185307 * rand())
        printf "%d\t%d\t%.4f\t%.8g\n", i, i, i * 1e-3, 1e-4 * exp(0.1 * g) } }' > "$T/one.tsv"
"$TOOL" switches "$T/one.tsv" --auto > "$T/one"
dl_check "one peak --auto: not bimodal, nothing counted, thresholds nan" \
    test "$(col bimodal "$T/one") $(col switches "$T/one") $(col low "$T/one")" = "0 0 nan"

# ---- against the daemon's own detector, fed the same steps
dl_start
dl_open c1
dl_cmd c1 "set-n 100"
dl_cmd c1 "set-phi 0.70"
dl_cmd c1 "set-rate 1e-2"
dl_cmd c1 "prepare"
dl_cmd c1 "run steps=3000"
dl_cmd c1 "wait"
dl_cmd c1 "get-stress"
m=$(dl_kv "$DL_REPLY" sxy)
lo=$(awk -v m="$m" 'BEGIN { printf "%.17g", 0.97 * m }')
hi=$(awk -v m="$m" 'BEGIN { printf "%.17g", 1.03 * m }')
dl_cmd c1 "set-switch low=$lo high=$hi"
dl_close c1
timeout 60 "$DL_BIN/rheoctl" --socket "$DL_SOCK" follow stress every=1 --then "run steps=10000" \
    --until-event finished > "$T/live.tsv" 2> "$T/live.err"
dl_open c2
dl_cmd c2 "get-switches"
daemon_sw=$(dl_kv "$DL_REPLY" switches)
daemon_solid=$(dl_kv "$DL_REPLY" dwell_strain_solid)
daemon_frac=$(dl_kv "$DL_REPLY" frac_solid)
"$TOOL" switches "$T/live.tsv" --low "$lo" --high "$hi" > "$T/live"
dl_check "live: the daemon switched at least 4 times in 10000 steps ($daemon_sw)" test "${daemon_sw:-0}" -ge 4
dl_check "live: the tool counts the daemon's switches ($(col switches "$T/live") = $daemon_sw)" \
    test "$(col switches "$T/live")" = "$daemon_sw"
dl_check "live: and its mean solid dwell and solid fraction" \
    bash -c "$(declare -f near); near $(col dwell_strain_solid "$T/live") $daemon_solid 1e-9 && near $(col frac_solid "$T/live") $daemon_frac 1e-6"
dl_close c2

# ---- bad input
"$TOOL" switches "$T/tele.tsv" --column nope --auto > /dev/null 2> "$T/err"
st=$?
dl_check "a missing column: exit 2 and says which" bash -c "[ $st = 2 ] && grep -q 'must name step, time, strain and nope' '$T/err'"
printf 'step\ttime\tstrain\tsxy\n1\t1\t0.1\tx\n' > "$T/bad.tsv"
"$TOOL" switches "$T/bad.tsv" --auto > /dev/null 2> "$T/err"
st=$?
dl_check "a malformed row: exit 2 with FILE:LINE" bash -c "[ $st = 2 ] && grep -q 'bad.tsv:2: not a row of numbers' '$T/err'"
"$TOOL" switches "$T/tele.tsv" --low 1e-3 --high 1e-4 > /dev/null 2> "$T/err"
st=$?
dl_check "thresholds out of order: exit 2" bash -c "[ $st = 2 ] && grep -q 'low < high' '$T/err'"
"$TOOL" switches "$T/tele.tsv" --low 1e-4 > /dev/null 2> "$T/err"
dl_check "a low threshold without a high one: exit 2" test $? = 2

# ---- client/campaign/switching.sh over a campaign directory: the telegraph at phi 0.8, a
# series that stays fluid at 0.79, a point not finished and one without a series (left out)
SW=$(cd "$(dirname "$0")/.." && pwd)/client/campaign/switching.sh
C=$T/camp
mkpoint() { # mkpoint ID PHI RATE [finished|""] [SERIES_FILE]
    mkdir -p "$C/points/$1"
    printf '# test\nphi=%s rate=%s n=100 seed=1 skip=0 measure=1\n' "$2" "$3" > "$C/points/$1/point.txt"
    [ "${4:-}" != finished ] || : > "$C/points/$1/done"
    [ -z "${5:-}" ] || cp "$5" "$C/points/$1/series.tsv"
}
awk 'BEGIN { srand(5); print "step\ttime\tstrain\tgdot\tsxy"
    for (i = 1; i <= 1200; i++) printf "%d\t%d\t%.6f\t0.001\t%.8g\n", i, i, i * 0.001, 1e-4 * (1 + 0.05 * (rand() - 0.5)) }' > "$T/flat.tsv"
mkpoint phi0.8_rate1e-3 0.8 1e-3 finished "$T/tele.tsv"
mkpoint phi0.79_rate1e-3 0.79 1e-3 finished "$T/flat.tsv"
mkpoint phi0.8_rate1e-4 0.8 1e-4 "" "$T/tele.tsv"
mkpoint phi0.8_rate1e-2 0.8 1e-2 finished
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --name t --figdir "$T/figs" > "$T/out" 2> "$T/err"
st=$?
R=$C/switching-t.tsv
row() { awk -F'\t' -v id="$1" -v c="$2" 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next } $1 == id { print $h[c] }' "$R"; }
dl_check "switching.sh: runs (exit $st), the two finished points with a series only" \
    bash -c "[ $st = 0 ] && [ \$(tail -n +2 '$R' | wc -l) = 2 ]"
dl_check "switching.sh: the telegraph's 15 switches, 7 solid dwells of 0.05, a third of it solid" \
    bash -c "$(declare -f row near); R='$R'
        [ \$(row phi0.8_rate1e-3 switches) = 15 ] && [ \$(row phi0.8_rate1e-3 n_solid) = 7 ] &&
        near \$(row phi0.8_rate1e-3 dwell_solid) 0.05 0.002 && near \$(row phi0.8_rate1e-3 frac_solid) 0.3333 0.01"
dl_check "switching.sh: the mean stress of the telegraph, 4e-4 (2/3 at 1e-4, 1/3 at 1e-3)" \
    bash -c "$(declare -f row near); R='$R'; near \$(row phi0.8_rate1e-3 sigma_mean) 4e-4 1e-5"
dl_check "switching.sh: the fluid series has no switch and no solid time" \
    bash -c "$(declare -f row); R='$R'; [ \$(row phi0.79_rate1e-3 switches) = 0 ] && [ \$(row phi0.79_rate1e-3 frac_solid) = 0 ]"
if command -v gnuplot > /dev/null; then
    dl_check "switching.sh: the figure is a PNG, no temporary left" \
        bash -c "[ \"\$(head -c 8 '$T/figs/t.png' | od -An -tx1 | tr -d ' \n')\" = 89504e470d0a1a0a ] && [ ! -e '$T/figs/.t.png.tmp' ]"
fi
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --name t2 --phis 0.79 --figdir "$T/figs" > /dev/null 2>&1
dl_check "switching.sh --phis 0.79: only that point" test "$(tail -n +2 "$C/switching-t2.tsv" | cut -f 2)" = 0.79
dl_check "switching.sh: each point's line on stdout names it" \
    bash -c "grep -q '^phi0.8_rate1e-3: 15 switches' '$T/out' && grep -q '^phi0.79_rate1e-3: 0 switches' '$T/out'"
# a second model at the telegraph's phi and rate: the table holds both, the figure gets a
# row per ladder (each panel titled with its ladder where a phi has several), and --only
# chooses
mkpoint phi0.8_rate1e-3_presetx 0.8 1e-3 finished "$T/flat.tsv"
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --name t3 --figdir "$T/figs" > "$T/out" 2> "$T/err"
st=$?
dl_check "switching.sh: two points at one phi and rate: both in the table (exit $st)" \
    bash -c "[ $st = 0 ] && [ \$(tail -n +2 '$C/switching-t3.tsv' | wc -l) = 3 ]"
if command -v gnuplot > /dev/null; then
    dl_check "switching.sh: ... the figure has three rows, the two at phi 0.8 named by their ladders" \
        bash -c "grep -q 'multiplot layout 3,1 ' '$C/figdata/t3.gp' &&
            grep -q \"Symbol f} = 0.8 (presetx), \" '$C/figdata/t3.gp' && grep -q \"Symbol f} = 0.8, \" '$C/figdata/t3.gp' &&
            grep -q \"Symbol f} = 0.79, \" '$C/figdata/t3.gp' && [ -s '$T/figs/t3.png' ]"
fi
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --name t4 --only '_presetx$' --figdir "$T/figs" > "$T/out" 2> "$T/err"
st=$?
dl_check "switching.sh --only _presetx\$: that point alone, no switch in its flat series (exit $st)" \
    bash -c "[ $st = 0 ] && [ \"\$(tail -n +2 '$C/switching-t4.tsv' | cut -f 1,8)\" = \"\$(printf 'phi0.8_rate1e-3_presetx\t0')\" ]"
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --only '(' > /dev/null 2> "$T/err"
st=$?
dl_check "switching.sh --only that is not a regular expression: refused (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'not an extended regular expression' '$T/err'"
rm -rf "$C/points/phi0.8_rate1e-3_presetx"
PATH=$DL_BIN:$PATH "$SW" "$C" --low 5e-4 --high 2e-4 > /dev/null 2> "$T/err"
st=$?
dl_check "switching.sh: thresholds out of order refused (exit $st)" bash -c "[ $st = 1 ] && grep -q '0 < --low < --high' '$T/err'"
PATH=$DL_BIN:$PATH "$SW" "$C" --low 2e-4 --high 5e-4 --phis 0.5 --figdir "$T/figs" > /dev/null 2> "$T/err"
st=$?
dl_check "switching.sh: no point with a series at the phi asked: an error (exit $st)" \
    bash -c "[ $st = 1 ] && grep -q 'streamed its stress' '$T/err'"

dl_stop
dl_finish
