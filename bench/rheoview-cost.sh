#!/usr/bin/env bash
# What a live view costs the daemon: the wall time of `run steps=K` on a small, fast sample
# (N = 400, about 40-60k steps a second here) with
#   none      no client subscribed;
#   rheoview  rheoview attached (its adaptive every=, status/get-stress 4 times a second,
#             get-hist at most 1% of the time) and one browser reading its event stream (curl);
#   every1    a plain client subscribed to every step's stress (rheoctl follow every=1), the
#             subscriber rheoview avoids being;
# in `rounds` interleaved rounds.  Two measures: the wall-clock step rate, which on a shared
# machine swings with the neighbours' load, and the daemon's own CPU time per step (user +
# system of both its threads, /proc/PID/stat), which is what a client adds to its work and
# far less sensitive to the neighbours.  Prints one line per round and the medians, side by
# side.  No assertion.
#
#   bench/rheoview-cost.sh [build=build] [rounds=5] [steps=200000] [n=400]
set -euo pipefail
build=build rounds=5 steps=200000 n=400
for kv in "$@"; do eval "${kv%%=*}=\${kv#*=}"; done
bin=$(cd "$build/bin" && pwd)
tmp=$(mktemp -d /tmp/rheoview-cost.XXXXXX)
sock=$tmp/s
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    [ -z "${dpid:-}" ] || kill "$dpid" 2>/dev/null || true
    wait 2>/dev/null || true
    rm -rf "$tmp"
}
trap cleanup EXIT

"$bin/rheod" --socket "$sock" --data-dir "$tmp/d" --log "$tmp/log" 2>"$tmp/err" &
dpid=$!
for _ in $(seq 100); do [ -S "$sock" ] && break; sleep 0.05; done
"$bin/rheoctl" -s "$sock" -q -f - >/dev/null <<EOF
set-n $n
prepare
set-rate 0.01
run steps=20000
wait
EOF

cpu_ticks() { awk '{ print $14 + $15 }' "/proc/$dpid/stat"; }
hz=$(getconf CLK_TCK)
timed_run() { # prints "steps/s cpu-us/step" of one run steps=$steps
    local t0 t1 c0 c1
    c0=$(cpu_ticks)
    t0=$(date +%s.%N)
    printf 'run steps=%s\nwait\n' "$steps" | "$bin/rheoctl" -s "$sock" -q -f - >/dev/null
    t1=$(date +%s.%N)
    c1=$(cpu_ticks)
    awk -v k="$steps" -v a="$t0" -v b="$t1" -v c="$c0" -v d="$c1" -v hz="$hz" \
        'BEGIN { printf "%.0f/%.2f", k / (b - a), (d - c) / hz / k * 1e6 }'
}

with_none() { timed_run; }
with_rheoview() {
    "$bin/rheoview" --socket "$sock" --listen 127.0.0.1:0 >"$tmp/rv.out" 2>"$tmp/rv.err" &
    local rv=$! url=
    for _ in $(seq 100); do
        url=$(sed -n 's/^rheoview: \(http[^ ]*\) .*/\1/p' "$tmp/rv.out")
        [ -n "$url" ] && break
        sleep 0.05
    done
    curl -s -N "${url}events" >/dev/null &
    local reader=$!
    sleep 1.5 # connected, subscribed, the first get-hist done
    timed_run
    kill "$reader" "$rv"
    wait "$reader" "$rv" 2>/dev/null || true
}
with_every1() {
    "$bin/rheoctl" -s "$sock" -q follow stress every=1 >/dev/null &
    local f=$!
    sleep 0.5
    timed_run
    kill "$f"
    wait "$f" 2>/dev/null || true
}

printf '%-6s %14s %14s %14s   (steps/s / daemon CPU us per step; N=%s, %s steps a run)\n' \
    round none rheoview every1 "$n" "$steps"
all=()
for r in $(seq "$rounds"); do
    a=$(with_none)
    b=$(with_rheoview)
    c=$(with_every1)
    printf '%-6s %14s %14s %14s\n' "$r" "$a" "$b" "$c"
    all+=("$a $b $c")
done
printf '%s\n' "${all[@]}" | tr '/' ' ' | awk '
    function median(j,   n, k, x, y, t, a) {
        n = 0; for (k = 1; k <= NR; k++) a[++n] = v[j, k]
        for (x = 1; x <= n; x++) for (y = x + 1; y <= n; y++) if (a[y] < a[x]) { t = a[x]; a[x] = a[y]; a[y] = t }
        return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    { for (j = 1; j <= 6; j++) v[j, NR] = $j }
    END {
        for (j = 1; j <= 6; j++) m[j] = median(j)
        printf "%-6s %8.0f/%-5.2f %8.0f/%-5.2f %8.0f/%-5.2f\n", "median", m[1], m[2], m[3], m[4], m[5], m[6]
        printf "CPU per step against none: rheoview %+.1f%%, every1 %+.1f%%; step rate: rheoview %.3f, every1 %.3f\n",
            100 * (m[4] / m[2] - 1), 100 * (m[6] / m[2] - 1), m[3] / m[1], m[5] / m[1]
    }'
