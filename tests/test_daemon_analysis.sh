# The analysis commands on a live sample: get-hist returns exactly `rows` bins whose
# counts add up to n and whose density integrates to 1, set-series averages entries over K
# steps, the correlation is sampled only between corr-start and corr-stop, get-corr's C(0)
# is 1 and its table has the announced shape; every refusal leaves the sample answering.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_analysis "$1"
dl_check "daemon starts" dl_start || dl_finish
dl_open a
kv() { dl_kv "$DL_REPLY" "$1"; }
sum_col() { printf '%s\n' "${DL_ROWS[@]}" | awk -v c="$1" '{ s += $c } END { printf "%.12g", s }'; }

dl_cmd a "get-hist"
dl_check "get-hist before prepare: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "set-n 300"
dl_cmd a "set-phi 0.8"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.01"
dl_cmd a "get-hist"
dl_check "get-hist without samples: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "get-corr"
dl_check "get-corr before corr-start: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "
dl_cmd a "corr-start every=0"
dl_check "corr-start every=0: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "corr-start width=1e9"
dl_check "corr-start width beyond L/2: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "corr-start every=10 bins=40 width=1"
dl_check "corr-start" dl_prefix "$DL_REPLY" "ok every=10 bins=40 width=1 "
dl_cmd a "run steps=2000"
dl_cmd a "wait" 120
dl_check "run finished" dl_prefix "$DL_REPLY" "ok finished=1"

dl_cmd a "get-hist bins=25"
n=$(kv n)
dl_check "get-hist: table of 25 rows" test "$(kv rows)/${#DL_ROWS[@]}" = "25/25"
dl_check "get-hist: columns" test "$(kv cols)" = "lo,hi,centre,count,density,err"
dl_check "get-hist: n=2000 samples, one per step" test "$n" = 2000
dl_check "get-hist: counts add up to n" test "$(sum_col 4)" = "$n"
integral=$(printf '%s\n' "${DL_ROWS[@]}" | awk '{ s += ($2 - $1) * $5 } END { printf "%.9f", s }')
dl_check "get-hist: density integrates to 1 ($integral)" awk -v s="$integral" 'BEGIN { exit !(s > 0.999999 && s < 1.000001) }'
dl_check "get-hist: bins are contiguous" bash -c 'printf "%s\n" "$@" | awk "NR > 1 && \$1 != prev { bad = 1 } { prev = \$2 } END { exit bad }"' _ "${DL_ROWS[@]}"
dl_check "get-hist: bimodality keys" bash -c 'for k in bc bimodal ashman_d mu1 mu2 w1 w2 modes dip_sig; do [[ " $1 " == *" $k="* ]] || exit 1; done' _ "$DL_REPLY"
dl_check "get-hist: no nan or inf" bash -c '[[ " $1 " != *"=nan "* && " $1 " != *"inf "* ]]' _ "$DL_REPLY"
dl_check "get-hist: x_peak1 x_dip x_peak2 exactly with modes=2 ($(kv modes))" bash -c '
    m=$(sed -n "s/.* modes=\([0-9]*\) .*/\1/p" <<<" $1 "); n=0
    for k in x_peak1 x_dip x_peak2; do [[ " $1 " == *" $k="* ]] && n=$((n + 1)); done
    [ "$m" = 2 ] && [ $n = 3 ] || { [ "$m" != 2 ] && [ $n = 0 ]; }' _ "$DL_REPLY"
dl_cmd a "get-hist p log bins=5 window=100"
dl_check "get-hist p log window=100: 5 rows of 100 samples" test "$(kv rows)/$(kv n)/$(kv log)/$(kv series)" = "5/100/1/p"
dl_cmd a "get-hist q"
dl_check "get-hist of an unknown series: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "get-hist bins=1"
dl_check "get-hist bins=1: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "

dl_cmd a "get-corr"
dl_check "get-corr: table of 40 rows" test "$(kv rows)/${#DL_ROWS[@]}" = "40/40"
dl_check "get-corr: 200 samples (every 10 of 2000 steps)" test "$(kv samples)" = 200
dl_check "get-corr: C(0) = 1 at x = 0" test "${DL_ROWS[0]%% *} $(echo "${DL_ROWS[0]}" | awk '{ print $2 }')" = "0 1"
dl_check "get-corr: |C| <= 1 everywhere" bash -c 'printf "%s\n" "$@" | awk "{ if (\$2 > 1 || \$2 < -1) bad = 1 } END { exit bad }"' _ "${DL_ROWS[@]}"
# what cannot be computed is left out with a flag saying so, never written nan
dl_check "get-corr: no nan or inf" bash -c '[[ " $1 " != *"=nan "* && " $1 " != *"inf "* ]]' _ "$DL_REPLY"
has() { [[ " $DL_REPLY " == *" $1="* ]]; }
keys_iff() { # keys_iff FLAG KEY...: the keys are there exactly when FLAG=1
    local f=$1 k
    shift
    for k in "$@"; do
        if [ "$(kv "$f")" = 1 ]; then has "$k" || return 1; else ! has "$k" || return 1; fi
    done
}
dl_check "get-corr: fit=1 with xi xi_err a A B chi2_dof, fit=0 with fit_why alone ($(kv fit) $(kv fit_why))" \
    bash -c "$(declare -f has kv keys_iff); DL_REPLY='$DL_REPLY'; $(declare -f dl_kv); keys_iff fit xi xi_err a A B chi2_dof && { [ \"\$(kv fit)\" = 1 ] || has fit_why; }"
dl_check "get-corr: min=1 exactly with x_min C_min" \
    bash -c "$(declare -f has kv keys_iff dl_kv); DL_REPLY='$DL_REPLY'; keys_iff min x_min C_min"
dl_check "get-corr: zero=1 exactly with x_zero x_zero_err" \
    bash -c "$(declare -f has kv keys_iff dl_kv); DL_REPLY='$DL_REPLY'; keys_iff zero x_zero x_zero_err"
dl_check "get-corr: the integral length xi_int=$(kv xi_int) +- $(kv xi_int_err) is there and positive" \
    awk -v a="$(kv xi_int)" -v e="$(kv xi_int_err)" 'BEGIN { exit !(a > 0 && e >= 0) }'

dl_cmd a "corr-stop"
dl_check "corr-stop: was on" dl_prefix "$DL_REPLY" "ok was=1 "
dl_cmd a "get-corr"
dl_check "get-corr after corr-stop: err bad-state" dl_prefix "$DL_REPLY" "err bad-state "

dl_cmd a "set-series every=10"
dl_check "set-series every=10" dl_prefix "$DL_REPLY" "ok every=10 capacity="
dl_cmd a "run steps=1000"
dl_cmd a "wait" 120
dl_cmd a "get-hist bins=10"
dl_check "entries average 10 steps: 100 entries after 1000 steps" test "$(kv n)/$(kv every)" = "100/10"
dl_cmd a "set-series"
dl_check "set-series without every: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "get-stress"
dl_check "the sample still answers after the refusals" dl_prefix "$DL_REPLY" "ok sxy="
dl_cmd a "shutdown"
dl_wait_exit 20
dl_check "daemon exits 0 after shutdown (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "no sanitizer report" dl_sanitizer_clean
dl_finish
