#!/usr/bin/env bash
# rheoview against a live rheod, looked at by a headless Chromium (tests/rheoview_cdp.js
# drives it over the DevTools pipe): the page shows the values of get-stress/status, the
# plots fill, a switch forced by thresholds reaches the event log, the status line follows
# the daemon going away and coming back, the control panel drives it (only with --control),
# bad requests get the right HTTP status, a non-loopback --listen is refused, and browsers
# that never read their event stream cost neither the daemon nor rheoview's memory.  A
# screenshot is left in BUILD/test-output/rheoview.png.
#
# Needs chromium and node (Debian's packages, installed here with apt-get when missing);
# exits 77 (skipped, ctest SKIP_RETURN_CODE) when they cannot be had.  Takes about 60 s.
# RHEOVIEW=path tests another rheoview binary (a TSan build) against this build's rheod.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_rheoview "$1"
HERE=$(cd "$(dirname "$0")" && pwd)
RV=${RHEOVIEW:-$DL_BIN/rheoview}
OUT=$(cd "$DL_BIN/.." && pwd)/test-output
mkdir -p "$OUT"
PY=$(command -v /usr/bin/python3 || command -v python3)

RV_PID=
CDP_PID=
rv_cleanup() {
    # node takes its chromium with it on SIGTERM
    [ -z "$CDP_PID" ] || { kill -TERM "$CDP_PID" 2>/dev/null && sleep 0.5; }
    [ -z "$CDP_PID" ] || kill -KILL "$CDP_PID" 2>/dev/null
    [ -z "$RV_PID" ] || kill -KILL "$RV_PID" 2>/dev/null
    [ -z "$RV2_PID" ] || kill -KILL "$RV2_PID" 2>/dev/null
    [ -z "$STALL_PID" ] || kill -KILL "$STALL_PID" 2>/dev/null
    dl_cleanup
}
RV2_PID=
STALL_PID=
trap rv_cleanup EXIT

skip() {
    echo "SKIP: $*"
    echo "test_rheoview: 0 passed, 0 failed (skipped: $*)"
    exit 77
}

[ -x "$RV" ] || skip "no rheoview binary at $RV (was libmicrohttpd-dev missing when cmake ran?)"
# curl, chromium and node from Debian, installed when missing (root only)
need_pkg() { # need_pkg COMMAND PACKAGE
    command -v "$1" >/dev/null && return 0
    [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null || return 1
    echo "# installing $2 (apt-get)"
    DEBIAN_FRONTEND=noninteractive timeout 400 apt-get install -y -q --no-install-recommends "$2" \
        >>"$DL_TMP/apt.log" 2>&1 ||
        { timeout 200 apt-get update -q >>"$DL_TMP/apt.log" 2>&1 &&
            DEBIAN_FRONTEND=noninteractive timeout 400 apt-get install -y -q \
                --no-install-recommends "$2" >>"$DL_TMP/apt.log" 2>&1; }
    command -v "$1" >/dev/null
}
need_pkg curl curl || skip "curl is not installed and apt-get could not install it"
need_pkg chromium chromium || skip "chromium is not installed and apt-get could not install it"
need_pkg node nodejs || skip "node is not installed and apt-get could not install nodejs"
CHROMIUM=$(command -v chromium)

# ---- helpers ----

# rv_start OUTFILE ARGS...: starts rheoview; sets RV_URL, RV_PORT and LAST_PID.
rv_start() {
    local out=$1 i
    shift
    "$RV" --socket "$DL_SOCK" "$@" >"$out" 2>>"$out.err" &
    LAST_PID=$!
    RV_URL=
    for i in $(seq 1 100); do
        RV_URL=$(sed -n 's/^rheoview: \(http[^ ]*\) .*/\1/p' "$out")
        [ -n "$RV_URL" ] && break
        kill -0 "$LAST_PID" 2>/dev/null || break
        sleep 0.1
    done
    RV_PORT=$(sed -n 's/.*:\([0-9]*\)\/$/\1/p' <<<"$RV_URL")
    [ -n "$RV_URL" ]
}

# http_code [CURL ARGS...] PATH: the HTTP status of a request to the read-only rheoview.
http_code() {
    local path=${*: -1}
    curl -s -o "$DL_TMP/body" -w '%{http_code}' --max-time 10 "${@:1:$#-1}" "$BASE$path"
}

# The browser: cdp LINE sends a command to rheoview_cdp.js and reads its one-line answer.
cdp_start() {
    mkdir -p "$DL_TMP/profile"
    coproc CDP { exec node "$HERE/rheoview_cdp.js" "$CHROMIUM" "$1" "$DL_TMP/profile" 2>>"$DL_TMP/cdp.err"; }
    local line
    IFS= read -r -t 60 -u "${CDP[0]}" line && [ "$line" = ready ]
}
cdp() {
    CDP_OUT=
    printf '%s\n' "$1" >&"${CDP[1]}" || return 1
    IFS= read -r -t 30 -u "${CDP[0]}" CDP_OUT
}
# js EXPR: the value of EXPR in the page, JSON-encoded strings unquoted.
js() {
    cdp "eval $1"
    local v=$CDP_OUT
    v=${v#\"}
    v=${v%\"}
    printf '%s' "$v"
}
# js_wait SECONDS EXPR: waits until EXPR is true in the page.
js_wait() {
    local i n=$(($1 * 5))
    for ((i = 0; i < n; i++)); do
        [ "$(js "$2")" = true ] && return 0
        sleep 0.2
    done
    return 1
}
# same A B: A and B are the same number (as doubles).
same() {
    [ -n "$1" ] && [ -n "$2" ] && awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 == b + 0) }'
}
rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null; }
steps_per_s() { # steps_per_s SECONDS: the daemon's step rate over that long
    local s0 s1 t0 t1
    s0=$(dl_kv "$(dl_oneshot status)" step)
    t0=$(date +%s.%N)
    sleep "$1"
    s1=$(dl_kv "$(dl_oneshot status)" step)
    t1=$(date +%s.%N)
    awk -v a="$s0" -v b="$s1" -v t="$t0" -v u="$t1" 'BEGIN { printf "%.0f", (b - a) / (u - t) }'
}

# ---- the command line ----

for bad in 0.0.0.0:0 192.168.1.10:7180 "[::]:0" 10.0.0.1:80; do
    "$RV" --socket "$DL_SOCK" --listen "$bad" >"$DL_TMP/o" 2>"$DL_TMP/e"
    rc=$?
    dl_check "--listen $bad refused with exit status 2 (got $rc): $(head -c 90 "$DL_TMP/e")" \
        test "$rc" = 2 -a -n "$(grep -l 'refusing a non-loopback' "$DL_TMP/e")"
done
"$RV" --socket "$DL_SOCK" --listen nonsense >"$DL_TMP/o" 2>"$DL_TMP/e"
rc=$?
dl_check "--listen nonsense: exit status 2 (got $rc)" test "$rc" = 2
"$RV" --socket "$DL_SOCK" --listen 127.0.0.1:0 --www "$DL_TMP/nowhere" >"$DL_TMP/o" 2>"$DL_TMP/e"
rc=$?
dl_check "--www without the page's files: exit status 1, saying so (got $rc)" \
    test "$rc" = 1 -a -n "$(grep -l 'cannot open' "$DL_TMP/e")"

# docs/rheoview.md's option table against --help, both ways
doc_opts=$(awk -F'|' '/^\| `-/ { print $2 }' "$HERE/../docs/rheoview.md" | grep -o -- '--[a-z][a-z]*' | sort -u | tr '\n' ' ')
help_opts=$("$RV" --help | grep -o -- '--[a-z][a-z]*' | sort -u | tr '\n' ' ')
dl_check "docs/rheoview.md documents the options of --help ($help_opts= $doc_opts)" \
    test "$help_opts" = "$doc_opts"

# ---- a live daemon, a read-only rheoview ----

dl_check "daemon starts" dl_start || dl_finish
rate0=
dl_open a
dl_cmd a "set-n 400"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.01"
dl_cmd a "run forever"
dl_check "a programme runs: $DL_REPLY" dl_prefix "$DL_REPLY" "ok prog=run"
rate0=$(steps_per_s 3)
dl_note "daemon alone: $rate0 steps/s (N = 400)"

dl_check "rheoview starts and prints its URL" rv_start "$DL_TMP/rv1.out" --listen 127.0.0.1:0
RV_PID=$LAST_PID
BASE=${RV_URL%/}
P1=$RV_PORT
dl_note "$(cat "$DL_TMP/rv1.out")"

"$RV" --socket "$DL_SOCK" --listen "127.0.0.1:$P1" >"$DL_TMP/o" 2>"$DL_TMP/e"
rc=$?
dl_check "a second rheoview on the same port: exit status 1 ($(cat "$DL_TMP/e"))" \
    test "$rc" = 1 -a -n "$(grep -l 'in use' "$DL_TMP/e")"
c=$(http_code /)
dl_check "GET / is 200 (got $c)" test "$c" = 200
dl_check "GET / is the page" grep -q '<title>rheoview</title>' "$DL_TMP/body"
for f in /rheoview.js /rheoview.css /vendor/uplot/uPlot.iife.min.js /vendor/uplot/uPlot.min.css; do
    c=$(http_code "$f")
    dl_check "GET $f is 200 (got $c)" test "$c" = 200
done
c=$(http_code /no/such/page)
dl_check "an unknown path is 404 (got $c)" test "$c" = 404
c=$(http_code --path-as-is /../../etc/passwd)
dl_check "a path out of the www directory is 404 (got $c)" test "$c" = 404
big=$(head -c 40000 /dev/zero | tr '\0' a)
c=$(http_code -H "X-Big: $big" /)
dl_check "a 40 KB header is 431 (got $c)" test "$c" = 431
c=$(http_code -H "Host: rebind.example:$RV_PORT" /)
dl_check "a Host that is not this server is 403 (got $c; DNS rebinding)" test "$c" = 403
c=$(http_code -H "Host: localhost:$RV_PORT" /)
dl_check "Host localhost:PORT is served (got $c)" test "$c" = 200
c=$(http_code -X DELETE /)
dl_check "DELETE is 405 (got $c)" test "$c" = 405
c=$(http_code -X POST -H 'X-Rheoview: 1' /api/pause)
dl_check "POST /api/pause without --control is 403 (got $c)" test "$c" = 403
dl_cmd a "status"
dl_check "... and the daemon still runs" test "$(dl_kv "$DL_REPLY" state)" = running
# rheoview connects, measures the step rate and subscribes on its own clock: poll for it
# (up to 15 s on a loaded machine) rather than ask once
for _ in $(seq 150); do
    c=$(http_code /api/state)
    every=$(sed -n 's/.*"conn":{[^}]*"every":\([0-9]*\).*/\1/p' "$DL_TMP/body")
    [ "$c" = 200 ] && grep -q '"connected":true' "$DL_TMP/body" && [ "${every:-0}" -gt 1 ] && break
    sleep 0.1
done
dl_check "GET /api/state is 200 and says connected" \
    test "$c" = 200 -a -n "$(grep -l '"connected":true' "$DL_TMP/body")"
dl_note "subscribed at every=$every (about 50 records a second at this step rate)"
dl_check "a fast run is subscribed to every > 1 step (every=$every)" test "${every:-0}" -gt 1

# ---- the page in a browser ----

dl_check "headless chromium loads the page" cdp_start "$RV_URL" ||
    { cat "$DL_TMP/cdp.err"; dl_finish; }
dl_check "the status line says connected" \
    js_wait 15 "document.getElementById('status-line').dataset.state === 'connected'"
t0=$(date +%s)
dl_check "the plots hold more than 100 points within 15 s" js_wait 15 "window.rheoview.points() > 100"
dl_note "$(js 'window.rheoview.points()') points after $(($(date +%s) - t0)) s; $(js 'document.querySelectorAll(".uplot").length') uPlot charts"
dl_check "three uPlot charts drawn" test "$(js 'document.querySelectorAll(".uplot").length')" = 3
s0=$(dl_kv "$(dl_oneshot status)" step)
sleep 2
ps=$(js "document.getElementById('v-step').dataset.value")
s2=$(dl_kv "$(dl_oneshot status)" step)
dl_check "while running, the page's step is between the daemon's 2 s earlier and now ($s0 <= $ps <= $s2)" \
    awk -v a="$s0" -v p="$ps" -v b="$s2" 'BEGIN { exit !(p != "" && a <= p + 0 && p + 0 <= b) }'

# a switch forced by thresholds: the rate ramps from below low to above high
dl_cmd a "stop"
dl_cmd a "set-switch on=rate low=0.002 high=0.005"
dl_check "set-switch armed: $DL_REPLY" dl_prefix "$DL_REPLY" "ok on=rate"
dl_cmd a "ramp-shear 0.001 0.01 steps=3000"
dl_cmd a "wait" 60
dl_check "the daemon saw the switch" dl_async_has "event switch to=fluid"
dl_check "event switch appears in the page's log" \
    js_wait 10 "document.querySelector('#log li[data-event=switch]') !== null"
dl_check "... and as a marker on the series" test "$(js 'window.rheoview.switches()')" -ge 1
dl_check "event finished appears in the log" \
    js_wait 10 "document.querySelector('#log li[data-event=finished]') !== null"

# a programme paused half-way: the page must show exactly what the daemon says
dl_cmd a "run steps=2000000"
sleep 1.5
dl_cmd a "pause"
dl_check "paused: $DL_REPLY" dl_prefix "$DL_REPLY" "ok state=paused"
dl_cmd a "status"
st=$DL_REPLY
dl_cmd a "get-stress"
gs=$DL_REPLY
dl_check "the page follows status to state=paused" \
    js_wait 5 "document.getElementById('v-state').dataset.value === 'paused'"
sleep 1 # one update more than needed
for k in sxy p eta mu_eff sxy_now p_now; do
    pv=$(js "document.getElementById('v-$k').dataset.value")
    dl_check "page $k = get-stress $k ($pv vs $(dl_kv "$gs" $k))" same "$pv" "$(dl_kv "$gs" $k)"
done
for k in strain gdot step "done"; do
    pv=$(js "document.getElementById('v-$k').dataset.value")
    dl_check "page $k = status $k ($pv vs $(dl_kv "$st" $k))" same "$pv" "$(dl_kv "$st" $k)"
done
dl_check "page programme = status prog ($(dl_kv "$st" prog))" \
    test "$(js "document.getElementById('v-prog').dataset.value")" = "$(dl_kv "$st" prog)"
period=$(js 'fetch("/api/state").then(r => r.json()).then(j => j.conn.hist_period)')
dl_note "get-hist polled every $period s while running"
pstep=$(dl_kv "$st" step)
dl_check "a paused sample's histogram is fetched at once (the page's is of step $pstep)" \
    js_wait 5 "/\\(step ${pstep}[;)]/.test(document.getElementById('hist-note').textContent)"
dl_cmd a "get-hist sxy bins=40"
dl_check "page histogram verdict = get-hist bimodal ($(dl_kv "$DL_REPLY" bimodal))" \
    test "$(js "document.getElementById('hist-verdict').dataset.value")" = "$(dl_kv "$DL_REPLY" bimodal)"
dl_check "page histogram holds get-hist's $(dl_kv "$DL_REPLY" n) samples" \
    js_wait 3 "document.getElementById('hist-note').textContent.startsWith('n = $(dl_kv "$DL_REPLY" n),')"
cdp errors
dl_check "no JavaScript errors on the page ($CDP_OUT)" test "$CDP_OUT" = "[]"
cdp "shot $OUT/rheoview.png"
dl_check "screenshot written to $OUT/rheoview.png" \
    test "$CDP_OUT" = ok -a "$(stat -c %s "$OUT/rheoview.png" 2>/dev/null || echo 0)" -gt 20000

# ---- the daemon goes away and comes back ----

dl_close a
dl_oneshot shutdown >/dev/null
dl_wait_exit 20
dl_check "daemon shut down (exit $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "the status line says the daemon is away" \
    js_wait 10 "document.getElementById('status-line').dataset.state === 'away'"
dl_check "the log says the connection was lost" \
    js_wait 5 "[...document.querySelectorAll('#log li')].some(l => l.textContent.includes('rheoview lost rheod'))"
dl_check "daemon restarts" dl_start
dl_check "rheoview reconnects: the status line says connected again, connects=2" \
    js_wait 15 "document.getElementById('status-line').dataset.state === 'connected' && document.getElementById('status-line').dataset.connects === '2'"

# ---- --control ----

dl_open a
dl_cmd a "set-n 400"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.01"
dl_cmd a "run forever"
dl_check "a second rheoview with --control starts" rv_start "$DL_TMP/rv2.out" --listen 127.0.0.1:0 --control
RV2_PID=$LAST_PID
URL2=$RV_URL
for i in $(seq 1 100); do
    curl -s --max-time 5 "${URL2%/}/api/state" | grep -q '"connected":true' && break
    sleep 0.1
done
post() { # post PATH BODY [CURL ARGS]: POST to the --control rheoview; status in PC, body in $DL_TMP/body
    local path=$1 body=$2
    shift 2
    PC=$(curl -s -o "$DL_TMP/body" -w '%{http_code}' --max-time 40 -X POST --data-binary "$body" "$@" "${URL2%/}$path")
}
post /api/pause "" -H 'X-Rheoview: 1'
dl_check "POST /api/pause: 200 with the daemon's reply ($(cat "$DL_TMP/body"))" \
    test "$PC" = 200 -a -n "$(grep -l '"reply":"ok state=paused' "$DL_TMP/body")"
dl_cmd a "status"
dl_check "... and the daemon is paused" test "$(dl_kv "$DL_REPLY" state)" = paused
post /api/resume "" -H 'X-Rheoview: 1' -H "Origin: http://evil.example"
dl_check "a POST from another Origin is 403 (got $PC)" test "$PC" = 403
post /api/resume ""
dl_check "a POST without X-Rheoview: 1 is 403 (got $PC)" test "$PC" = 403
post /api/resume "" -H 'X-Rheoview: 1' -H "Host: rebind.example:$RV_PORT"
dl_check "a POST with a foreign Host is 403 (got $PC)" test "$PC" = 403
post /api/shutdown "" -H 'X-Rheoview: 1'
dl_check "POST /api/shutdown (not a control) is 404 (got $PC)" test "$PC" = 404
post /api/set-rate "0.01
shutdown" -H 'X-Rheoview: 1'
dl_check "a set-rate body that is not a number is 400 (got $PC)" test "$PC" = 400
post /api/set-rate "$(head -c 200 /dev/zero | tr '\0' 1)" -H 'X-Rheoview: 1'
dl_check "a 200-byte body is 413 (got $PC)" test "$PC" = 413
dl_cmd a "status"
dl_check "after the refusals the daemon is still there and paused" test "$(dl_kv "$DL_REPLY" state)" = paused

# the panel in the browser: resume, set-rate, and an error reply shown as such
cdp "eval location.href = '$URL2'"
dl_check "the control panel is shown with --control" \
    js_wait 15 "!document.getElementById('control').hidden"
js "document.querySelector('[data-cmd=resume]').click()" >/dev/null
dl_check "the panel's resume shows the daemon's ok" \
    js_wait 10 "document.getElementById('control-reply').textContent.includes('< ok state=running')"
js "document.getElementById('in-rate').value = '0.02'; document.querySelector('[data-cmd=set-rate]').click()" >/dev/null
dl_check "the panel's set-rate 0.02 shows ok gdot=0.02" \
    js_wait 10 "document.getElementById('control-reply').textContent.includes('< ok gdot=0.02')"
dl_cmd a "status"
dl_check "... and the daemon's rate is 0.02" same "$(dl_kv "$DL_REPLY" gdot)" 0.02
js "document.getElementById('in-rate').value = '99'; document.querySelector('[data-cmd=set-rate]').click()" >/dev/null
dl_check "the panel's set-rate 99 shows the daemon's err out-of-range" \
    js_wait 10 "document.getElementById('control-reply').textContent.includes('< err out-of-range') && document.getElementById('control-reply').dataset.ok === 'false'"
dl_check "the control replies are in the event log" \
    js_wait 5 "[...document.querySelectorAll('#log li')].some(l => l.textContent.includes('rheoview control: set-rate 0.02 -> ok'))"

# ---- browsers that never read ----

# Stalled clients: each opens /events with a 4 KiB receive buffer and never reads, so the
# server's sends block within a few updates.  rheoview keeps reading the daemon (no record
# dropped), the browser that reads keeps getting updates, and rheoview's memory stays put.
if [ -n "$PY" ]; then
    "$PY" - "$P1" 8 25 >"$DL_TMP/stall.out" 2>&1 <<'EOF' &
import socket, sys, time
port, n, secs = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
socks = []
for i in range(n):
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", port))
    s.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % port)
    socks.append(s)
print("stalled", n, flush=True)
time.sleep(secs)
EOF
    STALL_PID=$!
    # the reading browser goes back to the busy read-only rheoview
    cdp "eval location.href = '$BASE/'"
    js_wait 10 "document.getElementById('status-line').dataset.state === 'connected'" >/dev/null
    sleep 3
    st0=$(curl -s --max-time 10 "$BASE/api/state")
    r0=$(rss "$RV_PID")
    u0=$(js 'window.rheoview.updates()')
    rate1=$(steps_per_s 8)
    st1=$(curl -s --max-time 10 "$BASE/api/state")
    r1=$(rss "$RV_PID")
    u1=$(js 'window.rheoview.updates()')
    viewers=$(sed -n 's/.*"viewers":\([0-9]*\).*/\1/p' <<<"$st1")
    rec0=$(sed -n 's/.*"records":\([0-9]*\).*/\1/p' <<<"$st0")
    rec1=$(sed -n 's/.*"records":\([0-9]*\).*/\1/p' <<<"$st1")
    dropped=$(sed -n 's/.*"dropped":\([0-9]*\).*/\1/p' <<<"$st1")
    dl_note "$(cat "$DL_TMP/stall.out"); viewers=$viewers; rheoview RSS $r0 -> $r1 KiB over 8 s; records $rec0 -> $rec1"
    dl_note "daemon steps/s: alone $rate0, with two rheoviews, a browser and 8 stalled streams $rate1"
    dl_check "the stalled streams are open (viewers=$viewers >= 9)" test "${viewers:-0}" -ge 9
    dl_check "rheoview kept reading the daemon ($rec0 -> $rec1 records)" test "${rec1:-0}" -gt "${rec0:-0}"
    dl_check "the daemon dropped no record for rheoview (dropped=$dropped)" test "$dropped" = 0
    dl_check "the reading browser kept getting updates ($u0 -> $u1 in 8 s)" test $((u1 - u0)) -ge 10
    dl_check "the updates are throttled ($((u1 - u0)) in 8 s, at most 4 a second)" test $((u1 - u0)) -le 36
    allow=4096 # KiB; x4 for a sanitizer build (shadow memory)
    if ldd "$RV" 2>/dev/null | grep -qE 'lib(asan|tsan)'; then allow=$((allow * 4)); fi
    dl_check "rheoview's RSS grew by less than $allow KiB ($r0 -> $r1)" test $((r1 - r0)) -lt "$allow"
else
    dl_note "no python3: the stalled-stream checks were not run"
fi

# ---- the end ----

cdp quit
wait "$CDP_PID" 2>/dev/null
CDP_PID=
# the stalled streams are still open: rheoview must stop all the same
for pid in $RV_PID $RV2_PID; do
    kill -TERM "$pid"
    for i in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
        kill -KILL "$pid"
        wait "$pid" 2>/dev/null
        rc="still running after 10 s"
    else
        wait "$pid"
        rc=$?
    fi
    dl_check "rheoview exits 0 on SIGTERM within 10 s (got $rc)" test "$rc" = 0
done
RV_PID=
RV2_PID=
[ -z "$STALL_PID" ] || { kill "$STALL_PID" 2>/dev/null; wait "$STALL_PID" 2>/dev/null; }
STALL_PID=
dl_check "no sanitizer report from rheoview" \
    test -z "$(cat "$DL_TMP"/rv*.out.err 2>/dev/null | grep -E 'Sanitizer|runtime error:')"
if [ -n "$(cat "$DL_TMP"/rv*.out.err 2>/dev/null)" ]; then head -40 "$DL_TMP"/rv*.out.err; fi
dl_stop
dl_finish
