#!/usr/bin/env bash
# rheoctl against a real rheod: exit statuses, script mode, --get, follow, multi-line
# replies, timeouts, a daemon that dies, and a quick flow-curve.sh run.
#
# usage: test_rheoctl.sh BINDIR      (ctest passes the build's bin/ directory)
# One line per check ("ok   ..." or "FAIL ..."), then "test_rheoctl: N passed, M failed";
# exits non-zero when a check failed. Takes about 15 s; no command may take more than 30 s
# (60 s for flow-curve.sh), so a hang fails a check instead of the whole run.
set -u

BIN=${1:?usage: test_rheoctl.sh BINDIR}
R=$BIN/rheoctl
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# Short: a Unix socket path has to fit in 108 bytes.
tmp=$(mktemp -d /tmp/rheoctl-test.XXXXXX)
S=$tmp/s
unset RHEOD_SOCKET
passed=0
failed=0
daemon=

cleanup() {
    [ -z "$daemon" ] || kill "$daemon" 2> /dev/null
    [ -z "$daemon" ] || wait "$daemon" 2> /dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT

report() { # report OK DESCRIPTION
    if [ "$1" = 0 ]; then
        passed=$((passed + 1))
        echo "ok   $2"
    else
        failed=$((failed + 1))
        echo "FAIL $2"
        [ ! -s "$tmp/out" ] || sed 's/^/     stdout: /' "$tmp/out" | head -n 5
        [ ! -s "$tmp/err" ] || sed 's/^/     stderr: /' "$tmp/err" | head -n 5
    fi
}

# run ARGS...: rheoctl ARGS with stdout in $tmp/out, stderr in $tmp/err, status in $st.
# No check may hang the test: each command gets LIMIT seconds (status 124 past them).
LIMIT=30
run() {
    timeout "$LIMIT" "$R" "$@" > "$tmp/out" 2> "$tmp/err" < /dev/null
    st=$?
}

# expect STATUS DESCRIPTION ARGS...: runs rheoctl ARGS, checks its exit status.
expect() {
    local want=$1 desc=$2
    shift 2
    run "$@"
    [ "$st" = "$want" ]
    report $? "$desc (exit $st, want $want)"
}

is() { # is DESCRIPTION TEST...: reports whether the test command succeeds
    local desc=$1
    shift
    "$@"
    report $? "$desc"
}

out_is() { [ "$(cat "$tmp/out")" = "$1" ]; }
lines_of() { wc -l < "$1" | tr -d ' '; }

if [ ! -x "$R" ] || [ ! -x "$BIN/rheod" ]; then
    echo "FAIL rheoctl and rheod must both be built in $BIN"
    echo "test_rheoctl: 0 passed, 1 failed"
    exit 1
fi

# ---- without a daemon ----
expect 2 "no daemon: exit 2" --socket "$tmp/none" status
is "no daemon: the message says so" grep -q "cannot connect" "$tmp/err"
expect 2 "no socket given: usage error" status
expect 2 "unknown option: usage error" --socket "$S" --bogus status
expect 2 "a command with a newline in it is refused" --socket "$S" status $'\n'quit
expect 2 "a command over 4096 bytes is refused" --socket "$S" status "$(printf '%05000d' 0)"
expect 0 "--help" --help
is "--help prints usage" grep -q "^usage: rheoctl" "$tmp/out"

# ---- a daemon ----
# start_daemon ARGS...: rheod on $S (and ARGS); 0 once it answers, 1 if it died.
start_daemon() {
    "$BIN/rheod" --socket "$S" --data-dir "$tmp" --log "$tmp/rheod.log" "$@" < /dev/null &
    daemon=$!
    for _ in $(seq 100); do
        [ -S "$S" ] && "$R" --socket "$S" status > /dev/null 2>&1 && return 0
        kill -0 "$daemon" 2> /dev/null || break
        sleep 0.1
    done
    wait "$daemon" 2> /dev/null
    daemon=
    return 1
}
# TCP too, on a port picked at random; if that port is taken, Unix socket only.
port=$((20000 + RANDOM % 20000))
start_daemon --tcp "127.0.0.1:$port" || {
    port=
    start_daemon
} || {
    echo "FAIL rheod did not start: $(tail -n 3 "$tmp/rheod.log")"
    echo "test_rheoctl: $passed passed, $((failed + 1)) failed"
    exit 1
}
export RHEOD_SOCKET=$S
expect 0 "status: ok, exit 0 (socket from RHEOD_SOCKET)" status
is "status: reply on stdout" grep -q "^ok .*state=" "$tmp/out"
is "status: nothing on stderr" test ! -s "$tmp/err"
if [ -n "$port" ]; then
    expect 0 "--tcp 127.0.0.1:PORT" --tcp "127.0.0.1:$port" status --get state
    is "--tcp: the reply came" out_is empty
else
    echo "     (port taken: --tcp not checked)"
fi
expect 0 "--socket option" --socket "$S" set-n 200
expect 0 "set-phi" set-phi 0.8
expect 0 "prepare" prepare

# err replies
expect 1 "err reply: exit 1" set-phi 2
is "err reply: on stderr as sent" grep -q "^err [a-z-]* " "$tmp/err"
is "err reply: nothing on stdout" test ! -s "$tmp/out"
expect 1 "unknown command: exit 1" no-such-command
is "unknown command: err unknown-command" grep -q "^err unknown-command" "$tmp/err"

# --get
expect 0 "--get one key" status --get n
is "--get n prints 200" out_is 200
expect 0 "--get two keys" status --get n,state --get phi
is "--get n,state --get phi prints three values" out_is "200 ready 0.80000000000000004"
expect 1 "--get a key the reply lacks: exit 1" status --get no_such_key
expect 0 "--tsv" status --tsv
is "--tsv: header and values, same count" \
    test "$(head -n 1 "$tmp/out" | awk -F'\t' '{print NF}')" = \
    "$(tail -n 1 "$tmp/out" | awk -F'\t' '{print NF}')"

# multi-line replies are printed whole
expect 0 "help" help
k=$(head -n 1 "$tmp/out" | sed -n 's/.*lines=\([0-9]*\).*/\1/p')
is "help: 'ok lines=K' and exactly K more lines" test -n "$k" -a "$(lines_of "$tmp/out")" = $((k + 1))
is "help lists get-stress" grep -q "^# get-stress" "$tmp/out"
if "$R" help get-hist > /dev/null 2>&1; then
    run set-rate 1e-3 && run run steps=300 && run wait && expect 0 "get-hist table" get-hist bins=10
    rows=$(head -n 1 "$tmp/out" | sed -n 's/.*rows=\([0-9]*\).*/\1/p')
    is "get-hist: 'ok rows=K cols=...' and exactly K rows" \
        test -n "$rows" -a "$(lines_of "$tmp/out")" = $((rows + 1))
else
    echo "     (rheod has no get-hist: no table reply to check)"
fi

# ---- script mode ----
cat > "$tmp/script" << 'EOF'
# a script: comments, blank lines, trailing comments

set-rate 1e-3   # the rate
status
set-phi 2       # refused: out of range
status
EOF
expect 1 "script: stops at the first err, exit 1" -f "$tmp/script"
is "script: two replies before the err" test "$(lines_of "$tmp/out")" = 2
is "script: the err names file and line" grep -q "script:5: err" "$tmp/err"
expect 1 "script -k: goes on, exit 1" -k -f "$tmp/script"
is "script -k: three replies" test "$(lines_of "$tmp/out")" = 3
printf 'status\n\n   # nothing\nstatus\nget-stress' > "$tmp/s1"
timeout "$LIMIT" "$R" < "$tmp/s1" > "$tmp/out" 2> "$tmp/err"
report $? "script from stdin, last line without a newline: exit 0"
is "script from stdin: three replies" test "$(grep -c '^ok ' "$tmp/out")" = 3

printf 'run steps=100\nwait\nget-stress\n' > "$tmp/s2"
expect 0 "script with a run: exit 0" -f "$tmp/s2"
is "script: only replies on stdout" test "$(grep -vc '^ok ' "$tmp/out")" = 0
is "script: async 'event finished' on stderr" grep -q "^event finished" "$tmp/err"
expect 0 "script -q" -q -f "$tmp/s2"
is "script -q: no async lines" test ! -s "$tmp/err"
printf 'status\nquit\nstatus\n' > "$tmp/s3"
expect 0 "script ends at quit" -f "$tmp/s3"
is "script: nothing after quit" test "$(lines_of "$tmp/out")" = 2

# ---- follow ----
expect 0 "follow --count 7 with --then run" -q follow stress every=5 --count 7 --then "run steps=500"
is "follow: header and 7 rows" test "$(lines_of "$tmp/out")" = 8
is "follow: header has step and sxy" grep -q "^step.*	sxy" "$tmp/out"
is "follow: rows as wide as the header, all numbers" awk -F'\t' '
    NR == 1 { n = NF; next }
    NF != n { exit 1 }
    { for (i = 1; i <= NF; i++) if ($i !~ /^[-+0-9.eE]+$|^-?nan$|^-?inf$/) exit 1 }' "$tmp/out"
"$R" stop > /dev/null 2>&1
expect 0 "follow --until-event finished" follow every=20 --until-event finished --then "run steps=200"
is "follow: stopped at the event, rows up to it" test "$(lines_of "$tmp/out")" -ge 9 -a "$(lines_of "$tmp/out")" -le 12
is "follow: the event on stderr" grep -q "^event finished" "$tmp/err"

# ---- wait: progress only on a terminal, and --timeout ----
run run steps=2000
expect 0 "wait, stderr not a terminal" wait
is "wait: finished=1" grep -q "finished=1" "$tmp/out"
is "wait: no progress line when not a terminal" sh -c "! grep -q 'wait:' '$tmp/err'"
# An endless run, so that the check does not depend on how fast the simulation is.
run run forever
expect 2 "--timeout 1.3 on an endless wait: exit 2" --progress --timeout 1.3 wait
is "--timeout: the message says so" grep -q "no reply" "$tmp/err"
is "wait --progress: progress lines with steps/s on stderr" grep -q "wait:.*steps/s" "$tmp/err"
expect 0 "stop" stop

# ---- protocol scripts ----
RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/flow-curve.sh" --socket "$S" --n 200 --phi 0.8 \
    --rates "1e-2 3e-3" --skip-strain 0.05 --measure-strain 0.1 --max-rounds 1 \
    --out "$tmp/fc" > "$tmp/out" 2> "$tmp/err"
report $? "flow-curve.sh: 2 rates at N=200"
TSV=$tmp/fc/flow-curve.tsv
is "flow-curve.tsv: the header" \
    grep -q "^gdot	sigma	sigma_err	p	p_err	eta	eta_err	mu_eff	mu_eff_err" "$TSV"
is "flow-curve.tsv: a row per rate, highest first, sigma > 0, eta = sigma/gdot" awk -F'\t' '
    NR > 1 { n++; if (!($2 > 0) || ($6 - $2 / $1) ^ 2 > 1e-12 * $6 ^ 2) bad = 1
             if (n > 1 && !($1 < prev)) bad = 1; prev = $1 }
    END { exit (n != 2 || bad) }' "$TSV"
if command -v gnuplot > /dev/null 2>&1; then
    is "flow-curve.png: a PNG" sh -c "head -c 8 '$tmp/fc/flow-curve.png' | od -An -c | grep -q 'P   N   G'"
else
    echo "     (gnuplot not installed: flow-curve.png not checked)"
fi

RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/shear-ramp.sh" --socket "$S" --n 200 \
    --phi 0.8 --from 1e-3 --to 1e-2 --ramp-strain 0.2 --preshear 0.05 --out "$tmp/sr" \
    > "$tmp/out" 2> "$tmp/err"
report $? "shear-ramp.sh: up and down at N=200"
is "shear-ramp: both branches binned, rates within the ramp" awk -F'\t' '
    FNR == 1 { if ($0 != "gdot\tsigma\tsigma_err\tp\tn") bad = 1; next }
    { n[FILENAME]++; if (!($1 >= 0.9e-3 && $1 <= 1.1e-2)) bad = 1 }
    END { exit (bad || length(n) != 2) }' "$tmp/sr/ramp-up.tsv" "$tmp/sr/ramp-down.tsv"
is "shear-ramp: hysteresis area" grep -q "^area=" "$tmp/sr/hysteresis.txt"

RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --n 200 --phi 0.8 --rates "1e-2 3e-3" --skip-strain 0.05 --window-strain 0.2 \
    --refine 2 --out "$tmp/co" > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh: 2 rates and 2 refined at N=200"
is "coexistence: 4 rates in scan.tsv, each with a BC in (0, 1.5)" awk -F'\t' '
    NR > 1 { n++; if (!($8 > 0 && $8 < 1.5)) bad = 1 }
    END { exit (bad || n != 4) }' "$tmp/co/scan.tsv"
is "coexistence: histograms normalised (sum density*width = 1)" awk -F'\t' '
    FNR > 1 { s[FILENAME] += $5 * ($3 - $2) }
    END { for (f in s) if ((s[f] - 1) ^ 2 > 1e-6) exit 1 }' "$tmp"/co/hist-*.tsv
is "coexistence: best.txt names a rate" grep -q "^gdot=" "$tmp/co/best.txt"
is "coexistence: get-hist's verdict in scan.tsv (bimodal 0 or 1, dip_sig a number)" awk -F'\t' '
    NR == 1 { ok = ($10 == "bimodal" && $11 == "dip_sig"); next }
    { if (!($10 == "0" || $10 == "1") || $11 !~ /^[-+0-9.eE]+$/) ok = 0 }
    END { exit !ok }' "$tmp/co/scan.tsv"

# --phis: a hunt at each area fraction, each on a new sample, and the best (phi, rate) of all
# a window longer than the daemon's series (262144 entries): 3 strain at 1e-3, dt 0.01 is
# 300000 steps, binned as 150000 means of 2 steps, the whole window (not its newest 262144)
RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --n 200 --phi 0.8 --rates "1e-3" --skip-strain 0.01 --window-strain 3 --param dt=0.01 \
    --refine 0 --no-switches --out "$tmp/colong" > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh: one window of 300000 steps"
is "coexistence: the histogram holds the whole window (150000 means of 2 steps)" awk -F'\t' '
    NR > 1 { n += $4 } END { exit !(n >= 149990 && n <= 150010) }' "$tmp/colong/hist-1e-3.tsv"

# fixed thresholds: the detector armed over each window itself, no second window (windows
# past the start-up transient, which a fresh sample at 1e-2 needs ~0.3 strain for)
RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --n 200 --phi 0.8 --rates "1e-2 3e-3" --skip-strain 0.5 --window-strain 1 \
    --refine 0 --switch-thresholds 10,20 --out "$tmp/cot" > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh --switch-thresholds 10,20 (above every stress)"
is "coexistence --switch-thresholds: a row per rate, those thresholds, no switch, fluid all along" awk -F'\t' '
    NR > 1 { n++; if (!($2 == 10 && $3 == 20 && $4 == 0 && $NF > 0.999)) bad = 1 }
    END { exit (bad || n != 2) }' "$tmp/cot/switches.tsv"
is "coexistence --switch-thresholds: the sample sheared skip + window per rate, nothing more (strain 3)" \
    bash -c "'$R' status --get strain | awk '{ exit !(\$1 > 2.9999 && \$1 < 3.0001) }'"
mid=$(awk -F'\t' 'NR > 1 { s += $5; n++ } END { printf "%.6g,%.6g", 0.99 * s / n, 1.01 * s / n }' "$tmp/cot/series-1e-2.tsv")
RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --n 200 --phi 0.8 --rates "1e-2 3e-3" --skip-strain 0.5 --window-strain 1 \
    --refine 0 --switch-thresholds "$mid" --out "$tmp/cot2" > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh --switch-thresholds $mid (0.99 and 1.01 times the mean stress at 1e-2)"
is "coexistence --switch-thresholds around the mean: switches at 1e-2, both states held part of the time" awk -F'\t' '
    NR > 1 && $1 == "1e-2" { n++; fs = $12; ff = $NF; if (!($4 > 0 && fs > 0 && ff > 0 && fs + ff <= 1 + 1e-9)) bad = 1 }
    END { exit (bad || n != 1) }' "$tmp/cot2/switches.tsv"
is "coexistence --switch-thresholds: scan.tsv's balance is min(frac_solid, frac_fluid) (nan below 2 switches)" awk -F'\t' '
    NR == FNR { if (FNR > 1) { m = ($12 < $NF ? $12 : $NF); want[$1] = ($4 >= 2 ? sprintf("%.4g", m) : "nan") }; next }
    FNR == 1 { if ($12 != "balance") bad = 1; next }
    { n++; if ($12 != want[$1]) bad = 1 }
    END { exit (bad || n != 2) }' "$tmp/cot2/switches.tsv" "$tmp/cot2/scan.tsv"
is "coexistence --switch-thresholds: best.txt is the rate of the largest balance" awk -F'\t' '
    NR == FNR { if (FNR > 1 && $12 != "nan" && (k == "" || $12 > b)) { b = $12; k = $1 }; next }
    { got = $0 }
    END { exit !(k != "" && index(got, "gdot=" k " ") == 1) }' "$tmp/cot2/scan.tsv" "$tmp/cot2/best.txt"
RHEOCTL=$R timeout 20 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --switch-thresholds 2e-4,1e-4 --out "$tmp/cot3" > "$tmp/out" 2> "$tmp/err"
st=$?
is "coexistence --switch-thresholds with LOW >= HIGH: refused (exit $st)" bash -c "[ $st != 0 ] && grep -q 'LOW < HIGH' '$tmp/err'"

RHEOCTL=$R timeout 60 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --n 200 --phis 0.78,0.8 --rates "1e-2 3e-3" --skip-strain 0.05 --window-strain 0.2 \
    --refine 0 --out "$tmp/coh" > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh --phis 0.78,0.8: 2 rates each"
is "coexistence --phis: a scan per phi, at its phi (the daemon at phi 0.8 after the last)" bash -c "
    [ \$(tail -n +2 '$tmp/coh/phi0.78/scan.tsv' | wc -l) = 2 ] && [ \$(tail -n +2 '$tmp/coh/phi0.8/scan.tsv' | wc -l) = 2 ] &&
    '$R' status --get phi | awk '{ exit !(\$1 > 0.7999 && \$1 < 0.8001) }'"
is "coexistence --phis: hunt.tsv holds the 4 (phi, rate), distinct samples per phi" awk -F'\t' '
    NR > 1 { n++; m[$1] = m[$1] " " $5 }
    END { exit !(n == 4 && ("0.78" in m) && ("0.8" in m) && m["0.78"] != m["0.8"]) }' "$tmp/coh/hunt.tsv"
is "coexistence --phis: best.txt is the row of hunt.tsv ranked first (bimodal, then BC)" awk -F'\t' '
    NR == FNR { if (FNR > 1) { s = ($10 ~ /^[-+0-9.eE]+$/ ? $10 : $9) + ($11 == "1" ? 10 : 0)
                if (!k || s > best) { best = s; want = "phi=" $1 " gdot=" $2 " "; k = 1 } }; next }
    { got = $0 }
    END { exit !(index(got, want) == 1) }' "$tmp/coh/hunt.tsv" "$tmp/coh/best.txt"
is "coexistence --phis: hunt.gp draws each phi's solid share from its switches.tsv" bash -c "
    grep -qF \"phi0.78/switches.tsv | sort -g' using 1:12\" '$tmp/coh/hunt.gp' &&
    grep -qF \"phi0.8/switches.tsv | sort -g' using 1:12\" '$tmp/coh/hunt.gp'"
# --replot: the tables and figures again from the files, with no daemon (a socket nobody has)
cp -a "$tmp/coh" "$tmp/cor"
rm -f "$tmp/cor/best.txt" "$tmp/cor/hunt.tsv" "$tmp/cor"/phi*/best.txt
RHEOCTL=$R timeout 20 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$tmp/nobody.sock" \
    --n 200 --phis 0.78,0.8 --out "$tmp/cor" --replot > "$tmp/out" 2> "$tmp/err"
report $? "coexistence-hunt.sh --replot of the --phis hunt, no daemon"
is "coexistence --replot: best.txt and hunt.tsv, the whole and per phi, as the hunt wrote them" bash -c "
    cmp -s '$tmp/coh/best.txt' '$tmp/cor/best.txt' && cmp -s '$tmp/coh/hunt.tsv' '$tmp/cor/hunt.tsv' &&
    cmp -s '$tmp/coh/phi0.78/best.txt' '$tmp/cor/phi0.78/best.txt' && cmp -s '$tmp/coh/phi0.8/best.txt' '$tmp/cor/phi0.8/best.txt'"
RHEOCTL=$R timeout 20 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$tmp/nobody.sock" \
    --phis 0.78,0.79 --out "$tmp/cor" --replot > "$tmp/out" 2> "$tmp/err"
st=$?
is "coexistence --replot of an area fraction not hunted: refused (exit $st), naming the missing scan" bash -c "
    [ $st != 0 ] && grep -q 'no $tmp/cor/phi0.79/scan.tsv' '$tmp/err'"
RHEOCTL=$R timeout 20 bash "$SRC/client/protocols/coexistence-hunt.sh" --socket "$S" \
    --phis 0.78,0.8 --no-prepare --out "$tmp/coh2" > "$tmp/out" 2> "$tmp/err"
st=$?
is "coexistence --phis with --no-prepare: refused (exit $st), nothing run" bash -c "
    [ $st != 0 ] && grep -q 'new sample at each area fraction' '$tmp/err' && [ ! -e '$tmp/coh2/hunt.tsv' ]"

# ---- a daemon that dies under a client ----
run run forever
timeout "$LIMIT" "$R" wait > "$tmp/out" 2> "$tmp/err" &
waiter=$!
# Kill only once the waiter is connected: status then counts two clients (it and us).
for _ in $(seq 50); do
    [ "$("$R" status --get clients 2> /dev/null)" -ge 2 ] 2> /dev/null && break
    sleep 0.1
done
sleep 0.2
kill -KILL "$daemon"
{ wait "$daemon"; } 2> /dev/null # (quiet: bash would report the kill)
daemon=
wait "$waiter"
st=$?
is "daemon killed during wait: exit 2 (exit $st)" test "$st" = 2
is "daemon killed: 'closed the connection'" grep -q "closed the connection" "$tmp/err"

echo "test_rheoctl: $passed passed, $failed failed"
[ "$failed" = 0 ]
