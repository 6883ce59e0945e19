# The rheometer's test scripts (client/protocols/creep-recovery.sh, step-strain.sh,
# yield-stress.sh, start-up.sh) against one daemon, at N = 100, where the physics says what
# they must find:
#   - creep of a Newtonian sample (phi 0.7, zeta 1) at the stress of rate control at 0.01:
#     eta_0 = 1/slope of J(t) equals the rate-controlled viscosity (measured before and
#     after the creep: their mean, half their difference in the error), within errors; the
#     liquid recovers nothing (|recovery| < 5%);
#   - creep and recovery of a jammed sample (phi 0.85): eta_0 n/a (a solid), the sample
#     recovers most of its strain;
#   - step strain: a jammed sample keeps a residual stress (residual=yes, G_e > 0), a dilute
#     one (phi 0.4) relaxes to zero (residual=no);
#   - start-up of the jammed sample: the overshoot's fields, the peak above the steady
#     stress, and the steady stress equal to a plain rate-controlled measurement after it;
#   - yield stress of the jammed sample: both methods find a stress between a fifth and
#     twice the steady stress of flow at 1e-3; the flow point of a synthetic amplitude
#     sweep is the log-interpolated crossing, exactly;
#   - bad options (negative times, zero stress/strain/rate, an unreachable daemon) give a
#     message naming the problem and a non-zero exit; --help exits 0.
# About a minute with a Release build.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_rheometer_tests "$1"
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
P=$SRC/client/protocols
export RHEOCTL=$DL_BIN/rheoctl
command -v gnuplot > /dev/null || dl_note "gnuplot not found: the scripts skip their PNGs"

dl_check "daemon starts" dl_start || dl_finish
S=(--socket "$DL_SOCK")
W=$DL_TMP/work
mkdir -p "$W"
ctl() { "$RHEOCTL" -q --socket "$DL_SOCK" "$@"; }
# res DIR QUANTITY [COLUMN]: a value of DIR/results.tsv (column 3: value, 4: error)
res() { awk -F'\t' -v q="$2" -v c="${3:-3}" '$1 == q { print $c }' "$1/results.tsv"; }
# ok_num X: X is a finite number
ok_num() { awk -v a="$1" 'BEGIN { exit !(a == a + 0 && a != "nan" && a != "inf" && a != "-inf") }'; }
# within A EA B EB K: |A - B| <= K sqrt(EA^2 + EB^2)
within() { awk -v a="$1" -v ea="$2" -v b="$3" -v eb="$4" -v k="$5" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= k * sqrt(ea * ea + eb * eb)) }'; }
cmp() { awk -v a="$1" -v b="$3" "BEGIN { exit !(a $2 b) }"; }
# fails_with MSG CMD...: CMD exits non-zero and its stderr contains MSG
fails_with() {
    local msg=$1 rc
    shift
    "$@" > "$W/out" 2> "$W/err"
    rc=$?
    [ $rc -ne 0 ] && grep -q -- "$msg" "$W/err"
}

# ---- bad options ----
dl_check "creep-recovery --creep-time -5: refused" \
    fails_with "creep-time must be positive" "$P/creep-recovery.sh" "${S[@]}" --creep-time -5
dl_check "creep-recovery --stress 0: refused" \
    fails_with "stress must not be zero" "$P/creep-recovery.sh" "${S[@]}" --stress 0
dl_check "creep-recovery --recovery-time x: not a number" \
    fails_with "recovery-time must be a number" "$P/creep-recovery.sh" "${S[@]}" --recovery-time x
dl_check "step-strain --strain 0: refused" \
    fails_with "strain must not be zero" "$P/step-strain.sh" "${S[@]}" --strain 0
dl_check "step-strain --relax-time -1: refused" \
    fails_with "relax-time must be positive" "$P/step-strain.sh" "${S[@]}" --relax-time -1
dl_check "step-strain with a rate above 10: refused" \
    fails_with "exceeds 10" "$P/step-strain.sh" "${S[@]}" --strain 1 --step-time 0.01
dl_check "start-up --rate 0: refused" \
    fails_with "rate must not be zero" "$P/start-up.sh" "${S[@]}" --rate 0
dl_check "start-up --rest-time -1: refused" \
    fails_with "rest-time must not be negative" "$P/start-up.sh" "${S[@]}" --rest-time -1
dl_check "yield-stress --from 0: refused" \
    fails_with "from must be positive" "$P/yield-stress.sh" "${S[@]}" --from 0
dl_check "yield-stress --time -1: refused" \
    fails_with "time must be positive" "$P/yield-stress.sh" "${S[@]}" --time -1
dl_check "yield-stress --flow-point with no file: refused" \
    fails_with "no file" "$P/yield-stress.sh" "${S[@]}" --flow-point "$W/none.tsv"
for s in creep-recovery step-strain start-up yield-stress; do
    dl_check "$s.sh: an unreachable daemon: a clear message, exit 1" \
        fails_with "no rheod to talk to" "$P/$s.sh" --socket "$DL_TMP/none.sock" --out "$W/x"
    dl_check "$s.sh --help: usage, exit 0" bash -c "'$P/$s.sh' --help | grep -q '^usage: $s.sh'"
done

# ---- the flow point of a synthetic sweep: crossing at gamma0 = sqrt(0.01 0.1) ----
printf 'gamma0\tgp\tgpp\n0.001\t3\t0.5\n0.01\t2\t1\n0.1\t1\t2\n1\t0.5\t3\n' > "$W/sweep.tsv"
"$P/yield-stress.sh" --sweep-only --flow-point "$W/sweep.tsv" --out "$W/fp" 2> /dev/null
fp=$(res "$W/fp" flow_point)
dl_check "flow point of a synthetic sweep: tau_f = $fp = sqrt(5) sqrt(0.01 x 0.1) (exact)" \
    awk -v a="$fp" 'BEGIN { b = sqrt(5) * sqrt(0.001); d = a / b - 1; exit !(d < 1e-5 && d > -1e-5) }'
printf 'gamma0\tgp\tgpp\n0.01\t2\t1\n0.1\t1.5\t1\n' > "$W/nosweep.tsv"
"$P/yield-stress.sh" --sweep-only --flow-point "$W/nosweep.tsv" --out "$W/fp2" 2> /dev/null
dl_check "... a sweep without a crossing: flow point n/a, said why" \
    test "$(res "$W/fp2" flow_point)" = n/a

# ---- Newtonian creep against rate control ----
ctl set-n 100 > /dev/null
ctl set-param zeta=1 > /dev/null
ctl set-phi 0.7 > /dev/null
ctl prepare > /dev/null
G=0.01
# eta_rate: rate-controlled viscosity at G (strain 3 of transient, 12 measured): "eta eta_err"
eta_rate() {
    ctl set-rate $G > /dev/null
    ctl run strain=3 > /dev/null && ctl wait > /dev/null
    ctl reset-stats > /dev/null
    ctl run strain=12 > /dev/null && ctl wait > /dev/null
    ctl get-stress --get eta,eta_err,sxy
}
read -r eta1 eta1_err sig < <(eta_rate)
"$P/creep-recovery.sh" "${S[@]}" --no-prepare --phi 0.7 --n 100 --stress "$sig" --creep-time 1500 \
    --recovery-time 200 --out "$W/cr70" 2> "$W/cr70.err"
dl_check "creep-recovery on the Newtonian sample ran" test -s "$W/cr70/results.tsv"
read -r eta2 eta2_err _ < <(eta_rate)
# rate control before and after the creep: their mean, the error with half their difference
# (an N = 100 sample's viscosity wanders beyond one window's error bar)
read -r eta eta_err < <(awk -v a="$eta1" -v ea="$eta1_err" -v b="$eta2" -v eb="$eta2_err" \
    'BEGIN { d = (a - b) / 2; printf "%.6g %.6g\n", (a + b) / 2, sqrt((ea * ea + eb * eb) / 4 + d * d) }')
dl_note "phi 0.7 zeta 1 N 100: rate-controlled eta = $eta1 +- $eta1_err before the creep, $eta2 +- $eta2_err after (gdot $G, sigma $sig)"
e0=$(res "$W/cr70" zero_shear_viscosity)
e0e=$(res "$W/cr70" zero_shear_viscosity 4)
dl_check "Newtonian creep: eta_0 = 1/slope of J(t) = $e0 +- $e0e equals rate control's $eta +- $eta_err (3 sigma)" \
    within "$e0" "$e0e" "$eta" "$eta_err" 3
rp=$(res "$W/cr70" recovery_percent)
dl_check "... a liquid recovers nothing: recovery $rp% (|R| < 5%)" \
    awk -v r="$rp" 'BEGIN { exit !(r == r + 0 && r < 5 && r > -5) }'
dl_check "... the TSV, the PNG (or gnuplot absent) and the compliance table" \
    bash -c "test -s '$W/cr70/compliance.tsv' && { ! command -v gnuplot > /dev/null || test -s '$W/cr70/creep-recovery.png'; }"
jok=$(awk -F'\t' -v s="$sig" 'NR > 1 { d = $3 - $2 / s; if (d < 0) d = -d; if (d > 1e-6 * ($3 < 0 ? -$3 : $3) + 1e-12) bad++ } END { print bad + 0 }' "$W/cr70/compliance.tsv")
dl_check "... J = gamma / sigma0 in every row ($jok off)" test "$jok" = 0

# ---- the jammed sample: creep and recovery, step strain, start-up, yield stress ----
ctl set-param zeta=0.1 > /dev/null
"$P/creep-recovery.sh" "${S[@]}" --phi 0.85 --n 100 --stress 2e-3 --creep-time 900 \
    --recovery-time 400 --out "$W/cr85" 2> "$W/cr85.err"
dl_check "jammed creep: eta_0 n/a (no steady flow), said why" \
    bash -c "test \"\$(awk -F'\t' '\$1 == \"zero_shear_viscosity\" { print \$3 }' '$W/cr85/results.tsv')\" = n/a"
rp=$(res "$W/cr85" recovery_percent)
je=$(res "$W/cr85" steady_state_compliance)
dl_check "... recovers $rp% of its strain (> 50%), J_e0 = $je > 0" \
    awk -v r="$rp" -v j="$je" 'BEGIN { exit !(r > 50 && j > 0) }'

"$P/step-strain.sh" "${S[@]}" --phi 0.85 --n 100 --strain 0.01 --relax-time 300 \
    --out "$W/ss85" 2> "$W/ss85.err"
ge=$(res "$W/ss85" equilibrium_modulus)
gee=$(res "$W/ss85" equilibrium_modulus 4)
dl_check "step strain, jammed: a residual stress (residual=$(res "$W/ss85" residual), G_e = $ge +- $gee > 0)" \
    bash -c "test '$(res "$W/ss85" residual)' = yes && awk -v g='$ge' -v e='$gee' 'BEGIN { exit !(g > 3 * e && g > 0) }'"
dl_check "... G(t) in log bins" test "$(awk 'END { print NR }' "$W/ss85/relaxation.tsv")" -gt 20
"$P/step-strain.sh" "${S[@]}" --phi 0.4 --n 100 --strain 0.01 --relax-time 100 \
    --out "$W/ss40" 2> "$W/ss40.err"
dl_check "step strain, dilute: relaxes to zero (residual=$(res "$W/ss40" residual), G_e = $(res "$W/ss40" equilibrium_modulus))" \
    test "$(res "$W/ss40" residual)" = no

"$P/start-up.sh" "${S[@]}" --phi 0.85 --n 100 --rate 1e-3 --strain 1.5 --steady-from 0.4 \
    --out "$W/su85" 2> "$W/su85.err"
pk=$(res "$W/su85" peak_stress)
gp=$(res "$W/su85" strain_at_peak)
ss=$(res "$W/su85" steady_stress)
sse=$(res "$W/su85" steady_stress 4)
dl_check "start-up, jammed: peak $pk at strain $gp, steady $ss +- $sse; peak >= steady, all numbers" \
    bash -c "for v in '$pk' '$gp' '$ss' '$sse'; do awk -v a=\"\$v\" 'BEGIN { exit !(a == a + 0) }' || exit 1; done; awk -v p='$pk' -v s='$ss' 'BEGIN { exit !(p >= s && s > 0) }'"
dl_check "... the overshoot fields: overshoot, overshoot_ratio, stress_overshoot=$(res "$W/su85" stress_overshoot)" \
    bash -c "ok=\$(awk -F'\t' '\$1 ~ /^(overshoot|overshoot_ratio|stress_overshoot|time_at_peak|steady_viscosity)\$/' '$W/su85/results.tsv' | wc -l); test \$ok = 5"
# a plain rate-controlled measurement on the sheared sample, at the same rate
ctl set-rate 1e-3 > /dev/null
ctl reset-stats > /dev/null
ctl run strain=1.5 > /dev/null && ctl wait > /dev/null
read -r rs rse < <(ctl get-stress --get sxy,sxy_err)
dl_check "... steady stress $ss +- $sse = rate control's $rs +- $rse (3 sigma)" within "$ss" "$sse" "$rs" "$rse" 3

"$P/yield-stress.sh" "${S[@]}" --phi 0.85 --n 100 --time 2000 --out "$W/ys85" 2> "$W/ys85.err"
ty=$(res "$W/ys85" yield_stress_tangent)
tye=$(res "$W/ys85" yield_stress_tangent 4)
tt=$(res "$W/ys85" yield_stress_threshold)
dl_check "yield stress, jammed: tangent crossing $ty +- $tye, threshold $tt, both in [0.2, 2] x the flow stress $rs" \
    awk -v a="$ty" -v b="$tt" -v s="$rs" -v e="$tye" 'BEGIN { exit !(a >= 0.2 * s && a <= 2 * s && b >= 0.2 * s && b <= 2 * s && e > 0) }'

dl_check "daemon shuts down cleanly" dl_stop
dl_finish
