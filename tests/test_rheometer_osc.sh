# The oscillatory rheometer tests of client/protocols/ (amplitude-sweep.sh,
# frequency-sweep.sh, thixotropy-3itt.sh) against a real daemon, at small N, on checks that
# fail when the physics, the analysis or the option handling is wrong:
#   - a viscous reference (phi 0.7 below jamming, strong drag zeta = 1: near-Newtonian; the
#     model has no solvent stress, so the stress comes from short-lived contacts) at a large
#     amplitude: G'' >> G' at every frequency, G''/omega = eta of a rate-controlled run of
#     the same sample within the combined errors, G'' ~ omega (slope 1);
#   - a jammed sample (phi 0.85, above the frictionless jamming point 0.843 that prepare
#     compresses to): G' > 10 G'' at small amplitude, G' independent of frequency (slope
#     0 within 0.05), no crossover in the frequency sweep; in the amplitude sweep the LVE
#     range ends, a flow point follows it, I3/I1 grows from < 1e-2 to > 5e-2;
#   - the 3ITT: the recovery of the jammed sample lies in (0, the stress ceiling]; a near-
#     Newtonian sample (no structure to break) recovers 100% within its errors; the
#     oscillatory variant on the jammed sample is solid again in interval 3 (G' > G'');
#   - bad options (negative times, an amplitude of zero, a frequency beyond the time
#     step's limit, an unreachable daemon, unknown options): a message that names the
#     problem and a non-zero exit, before the sample is touched.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_rheometer_osc "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
P=$SRC/client/protocols
export RHEOCTL=$DL_BIN/rheoctl
OUT=$DL_TMP/out
CWD=$DL_TMP/cwd # the scripts run here: they must leave nothing in the working directory
mkdir -p "$CWD"

dl_check "daemon starts" dl_start || dl_finish

# run NAME SCRIPT ARGS...: the script against the daemon, output in $DL_TMP/NAME.{out,err};
# sets RC.
run() {
    local name=$1 script=$2
    shift 2
    (cd "$CWD" && timeout 300 bash "$P/$script" --socket "$DL_SOCK" "$@") \
        > "$DL_TMP/$name.out" 2> "$DL_TMP/$name.err"
    RC=$?
}
# val FILE KEY: the value of KEY in a key=value file
val() { awk -F= -v k="$2" '$1 == k { print $2 }' "$1"; }
show_err() { [ "$RC" = 0 ] || tail -n 5 "$DL_TMP/$1.err"; }

# ---- bad options: a clear message, a non-zero exit, the sample untouched ----
for s in amplitude-sweep.sh frequency-sweep.sh thixotropy-3itt.sh; do
    run help "$s" --help
    dl_check "$s --help: exit 0 and the usage" test "$RC" = 0 -a -s "$DL_TMP/help.out"
    dl_check "$s --help: names the script" grep -q "^${s}:" "$DL_TMP/help.out"
    run bad "$s" --frobnicate 1
    dl_check "$s --frobnicate: non-zero exit, 'unknown option'" \
        sh -c "[ $RC != 0 ] && grep -q 'unknown option --frobnicate' '$DL_TMP/bad.err'"
    timeout 30 bash "$P/$s" --socket "$DL_TMP/no-such.sock" > /dev/null 2> "$DL_TMP/bad.err"
    RC=$?
    dl_check "$s on an unreachable daemon: non-zero exit, 'no rheod to talk to'" \
        sh -c "[ $RC != 0 ] && grep -q 'no rheod to talk to' '$DL_TMP/bad.err'"
done
run bad amplitude-sweep.sh --from 0
dl_check "amplitude-sweep --from 0: non-zero, '--from must be a positive number'" \
    sh -c "[ $RC != 0 ] && grep -q -- '--from must be a positive number' '$DL_TMP/bad.err'"
run bad frequency-sweep.sh --amplitude 0
dl_check "frequency-sweep --amplitude 0: non-zero, '--amplitude must be a positive number'" \
    sh -c "[ $RC != 0 ] && grep -q -- '--amplitude must be a positive number' '$DL_TMP/bad.err'"
run bad thixotropy-3itt.sh --t2 -10
dl_check "3itt --t2 -10: non-zero, '--t2 must be a positive number'" \
    sh -c "[ $RC != 0 ] && grep -q -- '--t2 must be a positive number' '$DL_TMP/bad.err'"
run bad thixotropy-3itt.sh --at "100 5000"
dl_check "3itt --at beyond --t3: non-zero, 'after the end of interval 3'" \
    sh -c "[ $RC != 0 ] && grep -q 'after the end of interval 3' '$DL_TMP/bad.err'"
run bad amplitude-sweep.sh --cycles 2 --skip 1
dl_check "amplitude-sweep --cycles 2 --skip 1: non-zero (no error bars from 1 cycle)" \
    sh -c "[ $RC != 0 ] && grep -q 'at least 2' '$DL_TMP/bad.err'"
# the limit of dt = 0.01: 2 pi/(16 dt) = 39.27
run bad frequency-sweep.sh --from 50 --to 1
dl_check "frequency-sweep --from 50 at dt 0.01: non-zero, 'beyond the limit of the time step'" \
    sh -c "[ $RC != 0 ] && grep -q 'beyond the limit of the time step dt=0.01' '$DL_TMP/bad.err'"
dl_check "... and the message gives the limit 39.27 and the Nyquist frequency 314.16" \
    sh -c "grep -q 'freq <= 2pi/(16 dt) = 39.2699' '$DL_TMP/bad.err' && grep -q 'pi/dt = 314.159' '$DL_TMP/bad.err'"
run bad thixotropy-3itt.sh --mode osc --freq 30 --param dt=0.02
dl_check "3itt --mode osc --freq 30 with --param dt=0.02: refused for that dt (limit 19.6)" \
    sh -c "[ $RC != 0 ] && grep -q 'dt=0.02' '$DL_TMP/bad.err'"
run bad thixotropy-3itt.sh --mode sideways
dl_check "3itt --mode sideways: non-zero, '--mode is rot or osc'" \
    sh -c "[ $RC != 0 ] && grep -q -- '--mode is rot or osc' '$DL_TMP/bad.err'"
dl_check "after the refusals the daemon holds no sample (nothing was prepared)" \
    sh -c "'$RHEOCTL' -q --socket '$DL_SOCK' status --get state | grep -qx empty"

# ---- the viscous reference ----
# phi 0.7, zeta 1, N 200: Newtonian over rates 1e-2 .. 3e-2 (eta ~ 0.21).  gamma0 = 3 at
# omega 0.01 and 0.004: rate amplitudes 0.03 and 0.012.
run visc frequency-sweep.sh --n 200 --phi 0.7 --param zeta=1 --amplitude 3 --from 0.01 \
    --to 0.004 --per-decade 2 --cycles 5 --out "$OUT/visc"
dl_check "viscous frequency sweep runs (rc $RC)" test "$RC" = 0
show_err visc
VT=$OUT/visc/frequency-sweep.tsv
dl_check "viscous: a row per frequency (2), header as documented" awk -F'\t' '
    NR == 1 { bad = ($0 != "gamma0\tomega\tGp\tGp_err\tGpp\tGpp_err\ttan_delta\ttan_delta_err\teta_star\teta_star_err\tG_star\tsigma0\tI3_I1\tI5_I1\tcycles") }
    NR > 1 { n++ } END { exit (bad || n != 2) }' "$VT"
dl_check "viscous: G'' > 5 |G'| at every frequency (G'' >> G')" awk -F'\t' '
    NR > 1 { g = $3 < 0 ? -$3 : $3; if (!($5 > 5 * g)) bad = 1 } END { exit bad }' "$VT"
# The rate-controlled viscosity of the same sample at the rms rate of the middle (gamma0
# omega / sqrt 2 between 0.0085 and 0.021): 0.015, in 8 windows of strain 4 after a strain
# of 2, with the windows' scatter as its error (at N = 200 the stress of this sample
# fluctuates over strains of several units: the block-averaging error of one window misses
# most of that).
ctl() { "$RHEOCTL" -q --socket "$DL_SOCK" "$@"; }
ctl set-rate 0.015 > /dev/null && ctl run strain=2 > /dev/null && ctl wait > /dev/null
for i in 1 2 3 4 5 6 7 8; do
    ctl reset-stats > /dev/null && ctl run strain=4 > /dev/null && ctl wait > /dev/null
    ctl get-stress --get eta
done > "$DL_TMP/visc-eta"
ETA=$(awk '{ n++; s += $1; q += $1 * $1 } END { m = s / n; printf "%.6g %.3g", m, sqrt((q - n * m * m) / (n - 1) / n) }' "$DL_TMP/visc-eta")
dl_check "viscous: rate-controlled viscosity at 0.015 from 8 windows" \
    test "$(wc -l < "$DL_TMP/visc-eta")" = 8
dl_note "eta(0.015) = $ETA; G''/omega: $(awk -F'\t' 'NR > 1 { printf "%.4g +- %.2g (omega %.3g)  ", $5 / $2, $6 / $2, $2 }' "$VT")"
dl_check "viscous: G''/omega = eta at each frequency within 3 combined standard errors" \
    awk -F'\t' -v eta="${ETA% *}" -v ee="${ETA#* }" '
    NR > 1 { d = $5 / $2 - eta; s = sqrt(($6 / $2) ^ 2 + ee ^ 2)
             if (!(eta > 0) || !(d < 3 * s && d > -3 * s)) bad = 1 } END { exit bad }' "$VT"
SL=$(val "$OUT/visc/frequency-sweep.txt" slope_gpp)
SLE=$(val "$OUT/visc/frequency-sweep.txt" slope_gpp_err)
dl_check "viscous: G'' ~ omega: slope $SL +- $SLE = 1 within 3 errors + 0.05" \
    awk -v s="$SL" -v e="$SLE" 'BEGIN { d = s - 1; if (d < 0) d = -d; exit !(s != "" && d < 3 * e + 0.05) }'
dl_check "viscous: the error bars come from the cycles (4 analysed, finite G'' errors)" awk -F'\t' '
    NR > 1 && !($15 == 4 && $6 > 0) { bad = 1 } END { exit bad }' "$VT"

# ---- no contacts at all: 10 disks at phi 0.001, drag only ----
# The drag pulls the disks onto the affine flow and carries no stress in this model, so
# the moduli are zero to rounding (against 1e-3 for the contact sample above), and the
# script still ends cleanly (no PNG of nothing on log axes).
run dilute frequency-sweep.sh --n 10 --phi 0.001 --param zeta=1 --amplitude 3 --from 0.01 \
    --to 0.01 --cycles 3 --out "$OUT/dilute"
dl_check "contact-free sample: the sweep runs (rc $RC)" test "$RC" = 0
show_err dilute
dl_check "contact-free sample: |G'| and |G''| < 1e-9 (no solvent stress, no contacts)" \
    awk -F'\t' 'NR == 2 { a = $3 < 0 ? -$3 : $3; b = $5 < 0 ? -$5 : $5; ok = (a < 1e-9 && b < 1e-9) }
    END { exit !(NR == 2 && ok) }' "$OUT/dilute/frequency-sweep.tsv"

# ---- the jammed sample ----
run jam-f frequency-sweep.sh --n 100 --phi 0.85 --amplitude 1e-3 --from 0.5 --to 0.005 \
    --per-decade 2 --out "$OUT/jam-f"
dl_check "jammed frequency sweep runs (rc $RC)" test "$RC" = 0
show_err jam-f
JT=$OUT/jam-f/frequency-sweep.tsv
dl_check "jammed: G' > 10 G'' > 0 at every frequency below 0.2" awk -F'\t' '
    NR > 1 && $2 < 0.2 { n++; if (!($3 > 10 * $5 && $5 > 0)) bad = 1 } END { exit (bad || n < 3) }' "$JT"
SL=$(val "$OUT/jam-f/frequency-sweep.txt" slope_gp)
dl_check "jammed: G' nearly independent of frequency (slope $SL, |slope| < 0.05)" \
    awk -v s="$SL" 'BEGIN { exit !(s != "" && s < 0.05 && s > -0.05) }'
dl_check "jammed: no crossover in the frequency sweep" \
    test "$(val "$OUT/jam-f/frequency-sweep.txt" crossovers)" = 0

run coarse frequency-sweep.sh --n 100 --phi 0.85 --from 20 --to 20 --cycles 3 --out "$OUT/coarse"
dl_check "omega = 20 at dt 0.01 (31 steps a cycle): runs, and notes the apparent G' = 0.102 G''" \
    sh -c "[ $RC = 0 ] && grep -q \"31 steps per cycle: a viscous stress shows G' = 0.102 G''\" '$DL_TMP/coarse.err'"

run jam-a amplitude-sweep.sh --n 100 --phi 0.85 --freq 0.05 --from 1e-4 --to 1 --per-decade 2 \
    --out "$OUT/jam-a"
dl_check "jammed amplitude sweep runs (rc $RC)" test "$RC" = 0
show_err jam-a
AT=$OUT/jam-a/amplitude-sweep.txt
GL=$(val "$AT" gamma_lve)
GF=$(val "$AT" gamma_f)
dl_note "amplitude sweep: $(tr '\n' ' ' < "$AT")"
dl_check "jammed: G' > 10 G'' at the smallest amplitude" awk -F'\t' '
    NR == 2 { exit !($3 > 10 * $5 && $5 > 0) }' "$OUT/jam-a/amplitude-sweep.tsv"
dl_check "jammed: the LVE range ends (gamma_lve=$GL) and a flow point follows (gamma_f=$GF)" \
    awk -v l="$GL" -v f="$GF" 'BEGIN { exit !(l + 0 > 1e-4 && f + 0 > l + 0 && f + 0 <= 1) }'
dl_check "jammed: at the flow point G' = G'' (g_f between the two moduli of the rows around it)" \
    awk -F'\t' -v f="$GF" -v g="$(val "$AT" g_f)" '
    NR > 1 && $1 + 0 <= f + 0 { a = $3; b = $5 } NR > 1 && $1 + 0 > f + 0 && !done { c = $3; d = $5; done = 1 }
    END { lo = b < c ? b : c; hi = a > d ? a : d; exit !(g >= lo && g <= hi && a > b && c < d) }' \
    "$OUT/jam-a/amplitude-sweep.tsv"
dl_check "jammed: tau_y < tau_f (the flow transition index > 1)" \
    awk -v r="$(val "$AT" tau_f_over_tau_y)" 'BEGIN { exit !(r + 0 > 1) }'
dl_check "jammed: I3/I1 < 0.01 in the linear range, > 0.05 at the largest amplitude" awk -F'\t' '
    NR == 2 { a = $13 } END { exit !(a < 0.01 && $13 > 0.05) }' "$OUT/jam-a/amplitude-sweep.tsv"

# ---- 3ITT ----
run th-jam thixotropy-3itt.sh --n 100 --phi 0.85 --low-rate 1e-3 --high-rate 1e-2 \
    --t1 1000 --t2 200 --t3 1000 --points 5 --at "200 600 1000" --out "$OUT/th-jam"
dl_check "3ITT (rot) on the jammed sample runs (rc $RC)" test "$RC" = 0
show_err th-jam
TT=$OUT/th-jam/thixotropy-3itt.txt
dl_note "3ITT jammed: $(tr '\n' ' ' < "$TT")"
dl_check "3ITT jammed: 15 points, 5 per interval, eta > 0" awk -F'\t' '
    NR > 1 { n[$1]++; if (!($5 > 0) || $2 != "rot") bad = 1 } END { exit (bad || n[1] != 5 || n[2] != 5 || n[3] != 5) }' \
    "$OUT/th-jam/thixotropy-3itt.tsv"
dl_check "3ITT jammed: the high rate thins (eta at 1e-2 < eta_ref / 3)" \
    awk -v h="$(val "$TT" high)" -v r="$(val "$TT" ref)" 'BEGIN { exit !(h > 0 && 3 * h < r) }'
B=$(val "$TT" stress_bound)
for t in 200 600 1000; do
    R=$(val "$TT" recovery_$t)
    E=$(val "$TT" recovery_${t}_err)
    dl_check "3ITT jammed: recovery at $t = $R +- $E% in (0, stress ceiling $B% + 3 errors]" \
        awk -v r="$R" -v e="$E" -v b="$B" 'BEGIN { exit !(r + 0 > 0 && r + 0 <= b + 3 * e && b + 0 > 100) }'
done
dl_check "3ITT: every eta of interval 3 below the ceiling (a point at a time)" awk -F'\t' -v b="$B" \
    -v r="$(val "$TT" ref)" 'NR > 1 && $1 == 3 && !($5 <= r * b / 100 + 3 * $6) { bad = 1 } END { exit bad }' \
    "$OUT/th-jam/thixotropy-3itt.tsv"

# strain 20 at the low rate, 8 points of strain 2.5 (a point's error: at least the scatter
# of the 6 reference points)
run th-new thixotropy-3itt.sh --n 200 --phi 0.7 --param zeta=1 --low-rate 1e-2 --high-rate 3e-2 \
    --t1 2000 --t2 200 --t3 2000 --points 8 --ref-points 6 --at "1000 2000" --out "$OUT/th-new"
dl_check "3ITT (rot) on the Newtonian sample runs (rc $RC)" test "$RC" = 0
show_err th-new
TT=$OUT/th-new/thixotropy-3itt.txt
dl_note "3ITT Newtonian: $(tr '\n' ' ' < "$TT")"
for t in 1000 2000; do
    R=$(val "$TT" recovery_$t)
    E=$(val "$TT" recovery_${t}_err)
    dl_check "3ITT Newtonian: recovery at $t = $R +- $E% is 100% within 3 errors" \
        awk -v r="$R" -v e="$E" 'BEGIN { d = r - 100; if (d < 0) d = -d; exit !(r != "" && d <= 3 * e) }'
done

run th-osc thixotropy-3itt.sh --n 100 --phi 0.85 --mode osc --amplitude 1e-3 --freq 0.2 \
    --point-cycles 2 --t1 300 --t2 100 --t3 600 --points 4 --at "600" --out "$OUT/th-osc"
dl_check "3ITT (osc-rot-osc) on the jammed sample runs (rc $RC)" test "$RC" = 0
show_err th-osc
TT=$OUT/th-osc/thixotropy-3itt.txt
dl_note "3ITT osc: $(tr '\n' ' ' < "$TT")"
dl_check "3ITT osc: intervals osc, rot, osc; 4 oscillation points in interval 1 (300/(2x31.4))" \
    awk -F'\t' 'NR > 1 { k[$1] = $2; n[$1]++ }
    END { exit !(k[1] == "osc" && k[2] == "rot" && k[3] == "osc" && n[1] == 4 && n[2] == 4) }' \
    "$OUT/th-osc/thixotropy-3itt.tsv"
dl_check "3ITT osc: solid again at the end of interval 3 (G' > G'' > 0), recovery > 0" awk -F'\t' \
    -v r="$(val "$TT" recovery_600)" 'NR > 1 && $1 == 3 { gp = $5; gpp = $9 } END { exit !(gp > gpp && gpp > 0 && r + 0 > 0) }' \
    "$OUT/th-osc/thixotropy-3itt.tsv"

if command -v gnuplot > /dev/null 2>&1; then
    dl_check "PNGs written: amplitude sweep, frequency sweep, 3ITT (both modes)" sh -c "
        for f in '$OUT/jam-a/amplitude-sweep.png' '$OUT/jam-f/frequency-sweep.png' \
                 '$OUT/th-jam/thixotropy-3itt.png' '$OUT/th-osc/thixotropy-3itt.png'; do
            head -c 8 \"\$f\" | od -An -c | grep -q 'P   N   G' || exit 1
        done"
else
    dl_note "gnuplot not installed: the PNGs are not checked"
fi
dl_check "no temporary file left under the output directories" \
    sh -c "! find '$OUT' -name '*.tmp' -o -name '.*.tsv' | grep -q ."
dl_check "nothing written to the working directory (all output under --out)" \
    test -z "$(ls -A "$CWD")"

dl_stop
dl_finish
