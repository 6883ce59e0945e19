# Stress control, oscillation and switching over the wire: set-stress, ramp-stress,
# the control stream, status and get-stress under stress control, the motor's events
# (saturated, arrested), oscillate + get-moduli, set-switch / get-switches and the switch
# events, and the errors of each.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_stress "$1"

dl_check "daemon starts" dl_start || dl_finish
dl_open a

keys_are() { [ "$(dl_keys "$DL_REPLY")" = "$1" ]; }
kv() { dl_kv "$DL_REPLY" "$1"; }
finite() { awk -v a="$1" 'BEGIN { exit !(a == a + 0 && a != "nan" && a != "inf" && a != "-inf") }'; }
# gt A B: A > B (numbers)
gt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 > b + 0) }'; }
async_count() {
    local l n=0
    for l in "${DL_ASYNC[@]}"; do dl_prefix "$l" "$1" && n=$((n + 1)); done
    echo $n
}
# near A B TOL: |A - B| <= TOL |B|
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; exit !(d <= t * m) }'; }
# the asynchronous lines of several commands in a row
ALL=()
cmd_all() {
    dl_cmd a "$1" "${2:-20}"
    ALL+=("${DL_ASYNC[@]}")
}

dl_cmd a "set-stress 0.001"
dl_check "set-stress before prepare: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "set-n 200"
dl_cmd a "set-phi 0.84"
dl_cmd a "prepare"
dl_check "prepare N=200 phi=0.84" dl_prefix "$DL_REPLY" "ok n=200 phi=0.83999999999999997 "

# ---- errors ----
dl_cmd a "set-stress -2e6"
dl_check "set-stress -2e6: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "set-stress 0.01 tau=0"
dl_check "set-stress tau=0: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "set-stress 0.01 max=11"
dl_check "set-stress max=11: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "set-stress 0.01 strain=1 time=2"
dl_check "set-stress with two lengths: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "set-stress 0.01 speed=2"
dl_check "set-stress speed=2: err bad-argument (unknown key)" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "ramp-stress 0.001 0.01 time=10 cubic"
dl_check "ramp-stress ... cubic: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "ramp-stress 0 0.01 time=10 log"
dl_check "ramp-stress log from 0: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "ramp-stress 0.001 0.01"
dl_check "ramp-stress without a length: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "oscillate amplitude=0.01 freq=50 cycles=2"
dl_check "oscillate freq=50 (under 16 steps a cycle): err out-of-range" \
    dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "oscillate amplitude=0.01 freq=0.1"
dl_check "oscillate without cycles: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "oscillate amplitude=0.01 freq=0.1 cycles=2 skip=2"
dl_check "oscillate skip=cycles: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "get-moduli"
dl_check "get-moduli before any oscillation: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "get-switches"
dl_check "get-switches before set-switch: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "set-switch low=2 high=1"
dl_check "set-switch low > high: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "set-switch low=1"
dl_check "set-switch low= alone: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "set-switch auto low=1 high=2"
dl_check "set-switch auto with thresholds: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "set-switch low=1 high=2 on=p"
dl_check "set-switch on=p: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "set-switch auto"
dl_check "set-switch auto without samples: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "

# ---- a jammed sample far above its yield stress: saturated ----
dl_cmd a "subscribe control every=500"
dl_check "subscribe control" test "$DL_REPLY" = "ok stream=control every=500 step=0"
cmd_all "set-stress 1 max=0.01"
dl_check "set-stress 1 max=0.01: reply keys" \
    keys_are "prog target until amount tau gamma max gdot motor replaced reset step"
dl_check "... from rest: gdot=0, motor=arrested, forever" \
    test "$(kv gdot)/$(kv motor)/$(kv until)" = "0/arrested/forever"
cmd_all "status"
dl_check "status under stress control: prog=stress with target, motor, sxy_f" \
    test "$(kv prog)/$(kv target)/$(dl_has "$DL_REPLY" " motor=" && echo m)" = "stress/1/m"
cmd_all "set-rate 0.01"
dl_check "set-rate under stress control: err busy" dl_prefix "$DL_REPLY" "err busy "
cmd_all "set-stress 1 time=100"
dl_check "a length on the running motor: replaced=1, max kept" \
    test "$(kv replaced)/$(kv max)" = "1/0.01"
cmd_all "wait" 60
dl_check "wait: finished=1" test "$(kv finished)" = 1
DL_ASYNC=("${ALL[@]}")
dl_check "event motor state=tracking, then state=saturated" \
    test "$(async_count "event motor state=tracking")/$(async_count "event motor state=saturated")" = "1/1"
sat=
for l in "${DL_ASYNC[@]}"; do dl_prefix "$l" "event motor state=saturated" && sat=$l; done
dl_check "saturated at the ceiling max=0.01" test "$(dl_kv "$sat" gdot)" = 0.01
rec=
for l in "${DL_ASYNC[@]}"; do dl_prefix "$l" "data control " && dl_has "$l" " motor=saturated" && rec=$l; done
dl_check "control records" test -n "$rec"
dl_check "control record keys" \
    test "$(dl_keys "$rec")" = "step time strain gdot sxy target sxy_f pstrain ptime motor"
dl_check "control record: target=1, motor=saturated, pstrain > 0" \
    test "$(dl_kv "$rec" target)/$(dl_kv "$rec" motor)/$(gt "$(dl_kv "$rec" pstrain)" 0 && echo p)" = "1/saturated/p"
dl_check "event finished prog=stress" dl_async_has "event finished "
dl_check "... with prog=stress" dl_has "$(printf '%s\n' "${DL_ASYNC[@]}" | grep '^event finished')" " prog=stress"
dl_cmd a "get-stress"
dl_check "get-stress under stress control: rate = 0.01 at the ceiling, rate_err finite" \
    test "$(finite "$(kv rate_err)" && echo f)/$(gt "$(kv rate)" 0.005 && echo r)" = "f/r"

# ---- target 0: the motor stops, then the jammed sample recoils and comes to rest ----
dl_cmd a "set-stress 0 time=400"
dl_check "set-stress 0 from flow" test "$(kv prog)/$(kv target)" = "stress/0"
dl_cmd a "wait" 120
dl_check "event motor state=arrested" dl_async_has "event motor state=arrested "
# where the motor stands at the end depends on when the commands above landed (wall
# clock): the sample may still be recoiling slowly, or the motor hunt about zero; so the
# test is that over a further window at zero stress the sample does not flow forwards (its
# mean rate is a recoil or zero) and the motor's rate stays small
dl_cmd a "set-stress 0 time=200"
dl_cmd a "reset-stats"
dl_cmd a "wait" 120
dl_cmd a "get-stress"
g0=$(kv rate)
dl_cmd a "status"
g1=$(kv gdot)
dl_check "at rest afterwards: mean rate $g0 <= 1e-6 (no forward flow), |gdot| = ${g1#-} < 2e-3" \
    awk -v g="$g0" -v h="$g1" 'BEGIN { exit !(g == g + 0 && g <= 1e-6 && h == h + 0 && h < 2e-3 && h > -2e-3) }'

# ---- a stress ramp ----
dl_cmd a "set-rate 0.003"
dl_cmd a "run time=100"
dl_cmd a "wait" 60
dl_cmd a "ramp-stress 0.008 0.012 time=100 log"
dl_check "ramp-stress: reply keys" \
    keys_are "prog from to mode until amount tau gamma max gdot replaced reset step"
dl_check "ramp-stress starts at the current rate" near "$(kv gdot)" 0.003 1e-12
dl_cmd a "wait" 60
dl_check "ramp-stress finishes: event finished prog=stress-ramp" \
    dl_has "$(printf '%s\n' "${DL_ASYNC[@]}" | grep '^event finished')" " prog=stress-ramp"
dl_cmd a "set-stress 0.01 tau=10 gamma=0.02"
dl_check "set-stress tau=10 gamma=0.02 as given, forever" \
    test "$(kv tau)/$(kv gamma)/$(kv until)" = "10/0.02/forever"
dl_cmd a "set-stress 0.011"
dl_check "a new target on a running motor keeps its settings" \
    test "$(kv tau)/$(kv gamma)/$(kv replaced)" = "10/0.02/1"
dl_cmd a "stop"
dl_check "stop the stress programme" dl_prefix "$DL_REPLY" "ok stopped=1 state=ready "
dl_cmd a "unsubscribe"

# ---- oscillation ----
dl_cmd a "prepare"
dl_cmd a "oscillate amplitude=0.002 freq=0.2 cycles=1000"
dl_check "oscillate: reply keys" \
    keys_are "prog amplitude freq period_steps cycles skip until amount replaced reset step"
dl_check "oscillate: 3142 steps a cycle, skip=1, 1000 cycles" \
    test "$(kv period_steps)/$(kv skip)/$(kv amount)" = "3142/1/3142000"
dl_cmd a "get-moduli"
dl_check "get-moduli while running: running=1" test "$(kv running)" = 1
dl_cmd a "stop"
dl_cmd a "set-phi 0.88"
dl_cmd a "prepare"
dl_cmd a "oscillate amplitude=0.002 freq=0.05 cycles=3"
dl_check "oscillate freq=0.05: 12566 steps a cycle" test "$(kv period_steps)" = 12566
dl_cmd a "wait" 60
dl_check "event finished prog=oscillate gdot=0" \
    dl_has "$(printf '%s\n' "${DL_ASYNC[@]}" | grep '^event finished')" " gdot=0 prog=oscillate"
dl_cmd a "get-moduli"
dl_check "get-moduli: reply keys" \
    keys_are "running amplitude freq period_steps cycles skip done analysed gp gp_err gpp gpp_err tan_delta eta_star i3 i5 sxy_mean step"
dl_check "get-moduli after the end: running=0, 2 cycles analysed" \
    test "$(kv running)/$(kv analysed)/$(kv "done")" = "0/2/3"
dl_check "jammed sample (phi 0.88): G' > 20 G'' > 0" \
    awk -v a="$(kv gp)" -v b="$(kv gpp)" 'BEGIN { exit !(a > 20 * b && b > 0) }'

# ---- switching ----
dl_cmd a "set-phi 0.8"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.003"
dl_cmd a "run time=300"
dl_cmd a "wait" 60
dl_cmd a "reset-stats"
dl_cmd a "run time=200"
dl_cmd a "wait" 60
dl_cmd a "get-stress"
mid=$(kv sxy)
lo=$(awk -v m="$mid" 'BEGIN { printf "%.6g", 0.95 * m }')
hi=$(awk -v m="$mid" 'BEGIN { printf "%.6g", 1.05 * m }')
dl_cmd a "set-switch low=$lo high=$hi"
dl_check "set-switch low high: reply" \
    test "$(dl_keys "$DL_REPLY")/$(kv on)/$(kv solid)" = "on low high smooth solid step/sxy/high"
dl_cmd a "run time=300"
dl_cmd a "wait" 60
nsw=$(async_count "event switch ")
dl_check "switch events around the mean stress ($nsw)" test "$nsw" -gt 2
sw1=
for l in "${DL_ASYNC[@]}"; do dl_prefix "$l" "event switch " && sw1=$l && break; done
dl_check "event switch keys" \
    test "$(dl_keys "$sw1")" = "to step time strain on value dwell_strain dwell_time"
dl_cmd a "get-switches"
# a mean of no dwells and the error of one are left out, never nan
sw_keys() { # the expected keys for n_solid, n_fluid
    local k="on low high state switches to_solid to_fluid rate_strain rate_time" st n
    for st in solid fluid; do
        n=$1
        shift
        k+=" n_$st"
        [ "$n" -lt 1 ] || k+=" dwell_strain_$st"
        [ "$n" -lt 2 ] || k+=" dwell_strain_${st}_err"
        [ "$n" -lt 1 ] || k+=" dwell_time_$st"
        [ "$n" -lt 2 ] || k+=" dwell_time_${st}_err"
        k+=" frac_$st"
    done
    echo "$k current_strain current_time strain time step"
}
dl_check "get-switches: reply keys (n_solid=$(kv n_solid) n_fluid=$(kv n_fluid))" \
    keys_are "$(sw_keys "$(kv n_solid)" "$(kv n_fluid)")"
dl_check "get-switches: no nan" bash -c '[[ " $1 " != *"=nan "* ]]' _ "$DL_REPLY"
dl_check "get-switches counts the events ($(kv switches))" test "$(kv switches)" = "$nsw"
dl_check "to_solid + to_fluid = switches" test $(($(kv to_solid) + $(kv to_fluid))) = "$(kv switches)"
dl_check "dwell times finite" \
    test "$(finite "$(kv dwell_time_solid)" && echo s)$(finite "$(kv dwell_time_fluid)" && echo f)" = sf
# the detector is part of a checkpoint: load brings back what get-switches said at the
# save, step included, and the loaded detector goes on as the saved one did
sw_saved=$DL_REPLY
dl_cmd a "save switch.h5"
dl_check "save with the detector on" dl_prefix "$DL_REPLY" "ok file=switch.h5 "
dl_cmd a "run time=100"
dl_cmd a "wait" 60
dl_cmd a "get-switches"
sw_after=$DL_REPLY
dl_check "(the run after the save changed the switch statistics)" test "$sw_after" != "$sw_saved"
dl_cmd a "load switch.h5"
dl_check "load switch.h5" dl_prefix "$DL_REPLY" "ok file=switch.h5 "
dl_cmd a "get-switches"
dl_check "get-switches after load: the reply at the save" test "$DL_REPLY" = "$sw_saved"
[ "$DL_REPLY" = "$sw_saved" ] || dl_note "saved: $sw_saved; loaded: $DL_REPLY"
dl_cmd a "run time=100"
dl_cmd a "wait" 60
dl_cmd a "get-switches"
dl_check "the same run after the load: the same get-switches" test "$DL_REPLY" = "$sw_after"
[ "$DL_REPLY" = "$sw_after" ] || dl_note "first: $sw_after; after load: $DL_REPLY"
dl_cmd a "reset-stats"
dl_cmd a "get-switches"
dl_check "reset-stats resets the switch counts, keeps the thresholds" \
    test "$(kv switches)/$(near "$(kv low)" "$lo" 1e-9 && echo same)" = "0/same"
dl_cmd a "run time=50"
dl_cmd a "wait" 60
dl_cmd a "set-switch auto"
# a short noisy window may or may not look bimodal: either answer must be well formed
auto_ok() {
    if dl_prefix "$DL_REPLY" "ok "; then
        gt "$(kv high)" "$(kv low)" && gt "$(kv ashman_d)" 2
    else
        dl_prefix "$DL_REPLY" "err bad-state " && dl_has "$DL_REPLY" "not bimodal"
    fi
}
dl_check "set-switch auto: thresholds at two peaks, or err bad-state not bimodal" auto_ok
dl_cmd a "set-switch off"
dl_check "set-switch off" dl_prefix "$DL_REPLY" "ok off=1 "
dl_cmd a "get-switches"
dl_check "get-switches after off: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "

dl_cmd a "help set-stress"
dl_check "help set-stress" dl_prefix "${DL_ROWS[0]}" "# set-stress SIGMA "

# ---- the protocol scripts against this daemon ----
SRC=$(cd "$(dirname "$0")/.." && pwd)
SCR=$DL_TMP/scripts
RHEOCTL=$DL_BIN/rheoctl timeout 120 bash "$SRC/client/protocols/stress-ramp.sh" \
    --socket "$DL_SOCK" --n 200 --phi 0.8 --rates "1e-2 3e-3" --time 200 --bins 4 \
    --out "$SCR/sr" > "$DL_TMP/sr.out" 2>&1
rc=$?
dl_check "stress-ramp.sh: rate curve, ramp up and down at N=200 (rc $rc)" test $rc = 0
[ $rc = 0 ] || tail -5 "$DL_TMP/sr.out"
curve_ok() {
    awk -F'\t' 'FNR == 1 { if ($0 != "target\tsigma\tgdot\tgdot_err\tn\tmotor_saturated") bad = 1; next }
        { n[FILENAME]++; if (!($2 > 0 && $3 > 0 && $5 > 1)) bad = 1 }
        END { exit (bad || length(n) != 2 || n[ARGV[1]] < 2 || n[ARGV[2]] < 2) }' "$@"
}
dl_check "stress-ramp.sh: both branches binned, positive stress and rate" \
    curve_ok "$SCR/sr/curve-up.tsv" "$SCR/sr/curve-down.tsv"
dl_check "stress-ramp.sh: the gnuplot script plots the rate-controlled curve beside them" \
    grep -q "rate/flow-curve.tsv" "$SCR/sr/stress-ramp.gp"
RHEOCTL=$DL_BIN/rheoctl timeout 120 bash "$SRC/client/protocols/coexistence-hunt.sh" \
    --socket "$DL_SOCK" --n 200 --phi 0.8 --rates "1e-2 3e-3" --skip-strain 0.05 \
    --window-strain 0.2 --refine 0 --out "$SCR/co" > "$DL_TMP/co.out" 2>&1
rc=$?
dl_check "coexistence-hunt.sh with switching statistics (rc $rc)" test $rc = 0
[ $rc = 0 ] || tail -5 "$DL_TMP/co.out"
dl_check "coexistence-hunt.sh: switches.tsv has a row per rate" awk -F'\t' '
    NR == 1 { if ($1 != "gdot" || $4 != "switches" || $8 != "dwell_strain_solid") bad = 1; next }
    { n++ } END { exit (bad || n != 2) }' "$SCR/co/switches.tsv"
dl_stop
dl_finish
