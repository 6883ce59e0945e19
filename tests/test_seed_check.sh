#!/usr/bin/env bash
# client/campaign/seed-check.sh: chi2/dof, the scatter ratio and the --vary comparison on
# results tables whose answers are known.
#  - Four seeds with values 1..4 and errors 1: mean 2.5, sem sqrt(5/3)/2, ratio sqrt(5/3),
#    chi2/dof 5/3; the same seeds shifted by 1 at a quarter of the dt: rel -1/3.5 and
#    z = -1/sqrt(2 sem^2); the parameters as collect.sh writes them (commas, any order).
#  - 300 groups of 5 Gaussian samples (awk's generator, Box-Muller) whose reported errors
#    are their true standard deviation: pooled chi2/dof within 4 sigma of 1; the same
#    samples reporting half their deviation: chi2/dof near 4, ratio near 2.
#  - A seed twice in one group, a table without an error column, too few seeds: refused.
#
# usage: test_seed_check.sh BINDIR      (ctest passes the build's bin/ directory)
set -u
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SC=$SRC/client/campaign/seed-check.sh
# shellcheck source=tests/daemon_lib.sh
source "$SRC/tests/daemon_lib.sh"
dl_init test_seed_check "$1" # its temporary directory and checks; no daemon is started
tmp=$DL_TMP
check() { dl_check "$@"; }
# near FILE COLUMN ROW VALUE TOL: the value in COLUMN of data row ROW is VALUE within TOL
near() {
    awk -F'\t' -v col="$2" -v row="$3" -v want="$4" -v tol="$5" '
        NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
        NR - 1 == row { v = $h[col]; d = v - want; if (d < 0) d = -d
            if (!(col in h) || d > tol) { printf "  %s row %d: %s, want %s +- %s\n", col, row, v, want, tol; exit 1 }
            found = 1 }
        END { exit found ? 0 : 1 }' "$1"
}
HDR=$'id\tphi\trate\tn\tseed\tparams\tsigma\tsigma_err\tp\tp_err\tmu_eff\tmu_eff_err'

# ---- the analytic case
mkdir -p "$tmp/a" "$tmp/b"
{
    printf '%s\tln_sd\tln_sd_err\n' "$HDR"
    for s in 1 2 3 4; do
        printf 'phi0.80_rate1e-5_n100_seed%s_dt0.19\t0.80\t1.01e-5\t100\t%s\tdt=0.19,mu=1\t%s\t1\t%s\t0.5\t0.3\t0.01\t0.%s\t0.05\n' $s $s $s $((2 * s)) $s
    done
} > "$tmp/a/results.tsv"
{
    printf '%s\n' "$HDR"
    for s in 1 2 3 4; do
        printf 'phi0.8_rate1e-5_n100_seed%s_dt0.0475\t0.8\t1.0e-5\t100\t%s\tmu=1,dt=0.0475\t%s\t1\t%s\t0.5\tnan\t0.01\n' $s $s $((s + 1)) $((2 * s))
    done
} > "$tmp/b/results.tsv"
"$SC" "$tmp/a" "$tmp/b" > "$tmp/log" 2>&1
st=$?
check "analytic: runs (exit $st)" [ $st = 0 ]
G=$tmp/b/seed-check.tsv
V=$tmp/b/seed-check-dt.tsv
check "analytic: two groups of four seeds" bash -c "$(declare -f near); near '$G' seeds 1 4 0 && near '$G' seeds 2 4 0"
check "analytic: sigma mean 2.5, sem sqrt(5/3)/2, ratio sqrt(5/3), chi2/dof 5/3" bash -c "$(declare -f near)
    near '$G' sigma 1 2.5 1e-9 && near '$G' sigma_sem 1 0.645497 1e-6 &&
    near '$G' sigma_ratio 1 1.29099 1e-5 && near '$G' sigma_chi2_dof 1 1.66667 1e-5"
check "analytic: p = 2, 4, 6, 8 with errors 0.5: ratio 2 sqrt(20/3), chi2/dof 80/3" bash -c "$(declare -f near)
    near '$G' p_ratio 1 5.16398 1e-5 && near '$G' p_chi2_dof 1 26.6667 1e-4"
check "analytic: a nan value is left out (mu_eff_k 0 in the second group)" bash -c "$(declare -f near)
    near '$G' mu_eff_k 2 0 0 && near '$G' mu_eff_k 1 4 0"
check "analytic: ln_sd where a table has it (0.1..0.4 +- 0.05: chi2/dof 20/3), k 0 where not" bash -c "$(declare -f near)
    near '$G' ln_sd 1 0.25 1e-9 && near '$G' ln_sd_chi2_dof 1 6.66667 1e-4 && near '$G' ln_sd_k 2 0 0"
check "analytic: dt compared, A the smaller dt, other parameters in any order" bash -c "$(declare -f near)
    [ \$(wc -l < '$V') = 2 ] && near '$V' dt_A 1 0.0475 0 && near '$V' dt_B 1 0.19 0 &&
    near '$V' sigma_rel 1 -0.285714 1e-5 && near '$V' sigma_z 1 -1.09545 1e-4 && near '$V' p_rel 1 0 0"
check "analytic: pooled sigma chi2/dof 5/3 over 6 dof on stdout" grep -q 'sigma chi2/dof = 1.67 (dof 6' "$tmp/log"

# ---- the statistical case: errors that are right, and errors that are half the truth
mkdir -p "$tmp/g"
awk -v OFS='\t' 'BEGIN {
    srand(12345)
    printf "id\tphi\trate\tn\tseed\tparams\tsigma\tsigma_err\tp\tp_err\tmu_eff\tmu_eff_err\n"
    for (g = 1; g <= 300; g++) for (s = 1; s <= 5; s++) {
        u1 = rand(); u2 = rand(); if (u1 < 1e-300) u1 = 1e-300
        x = sqrt(-2 * log(u1)) * cos(6.283185307179586 * u2)
        y = sqrt(-2 * log(u1)) * sin(6.283185307179586 * u2)
        rate = sprintf("%de-6", g)
        printf "phi0.8_rate%s_n100_seed%d\t0.8\t%s\t100\t%d\tdt=0.1\t%.10g\t0.002\t%.10g\t0.0005\t0.3\t0.01\n", \
            rate, s, rate, s, 1 + 0.002 * x, 2 + 0.001 * y
    }
}' > "$tmp/g/results.tsv"
"$SC" "$tmp/g" > "$tmp/log" 2>&1
st=$?
# 300 x 4 = 1200 dof: chi2/dof = 1 +- 0.041; sigma reports its true deviation, p half of it
check "statistical: runs (exit $st) with 300 groups" bash -c "[ $st = 0 ] && [ \$(wc -l < '$tmp/g/seed-check.tsv') = 301 ]"
pooled() { sed -n "s/.* $1 chi2\/dof = \([0-9.e+-]*\) (dof 1200,.*/\1/p" "$tmp/log"; }
cs=$(pooled sigma)
cp=$(pooled p)
check "statistical: right errors give pooled chi2/dof $cs within 4 x 0.041 of 1" \
    awk -v c="$cs" 'BEGIN { exit !(c != "" && c > 1 - 0.164 && c < 1 + 0.164) }'
check "statistical: errors half the truth give pooled chi2/dof $cp within 4 x 0.16 of 4" \
    awk -v c="$cp" 'BEGIN { exit !(c != "" && c > 4 - 0.66 && c < 4 + 0.66) }'
check "statistical: the mean ratio of p is near 2" awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    { s += $h["p_ratio"]; n++ } END { m = s / n; exit !(m > 1.8 && m < 2.1) }' "$tmp/g/seed-check.tsv"

# ---- refusals
mkdir -p "$tmp/dup" "$tmp/nocol" "$tmp/one"
cat "$tmp/a/results.tsv" > "$tmp/dup/results.tsv"
"$SC" "$tmp/a" "$tmp/dup" > "$tmp/log" 2>&1
st=$?
check "a seed twice in one group (the same table twice) is refused (exit $st)" \
    bash -c "[ $st != 0 ] && grep -q 'seed 1 twice' '$tmp/log' && [ ! -e '$tmp/dup/seed-check.tsv' ] && [ ! -e '$tmp/dup/seed-check.tsv.tmp' ]"
cut -f1-7 "$tmp/a/results.tsv" > "$tmp/nocol/results.tsv"
"$SC" "$tmp/nocol" > "$tmp/log" 2>&1
st=$?
check "a table without sigma_err is refused, naming the column (exit $st)" bash -c "[ $st != 0 ] && grep -q 'no column sigma_err' '$tmp/log'"
head -2 "$tmp/a/results.tsv" > "$tmp/one/results.tsv"
"$SC" "$tmp/one" > "$tmp/log" 2>&1
st=$?
check "one seed per point: nothing to check, said (exit $st)" bash -c "[ $st != 0 ] && grep -q 'no point has 2 seeds or more' '$tmp/log'"
"$SC" "$tmp/a" --vary 'dt;rm' > "$tmp/log" 2>&1
st=$?
check "--vary with a non-name is refused (exit $st)" [ $st != 0 ]
"$SC" "$tmp/nowhere" > "$tmp/log" 2>&1
st=$?
check "a missing directory is refused (exit $st)" bash -c "[ $st != 0 ] && grep -q 'no directory' '$tmp/log'"

dl_finish
