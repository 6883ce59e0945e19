#!/usr/bin/env bash
# Makes docs/rheoview.png: a small sample sheared at a fixed rate, then held at a stress
# below its flowing stress (the motor slows the rate down: the target line and the rate
# curve), with a switch detector on the rate, seen by rheoview --control in headless
# Chromium (tests/rheoview_cdp.js).  About a minute.
#
#   client/rheoview/screenshot.sh [BUILD_BIN] [OUT.png]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=$(cd "${1:-$root/build/bin}" && pwd)
out=${2:-$root/docs/rheoview.png}
tmp=$(mktemp -d /tmp/rheoview-shot.XXXXXX)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$tmp"
}
trap cleanup EXIT
"$bin/rheod" --socket "$tmp/s" --data-dir "$tmp/d" --log "$tmp/log" 2>"$tmp/err" &
pids+=($!)
for _ in $(seq 100); do [ -S "$tmp/s" ] && break; sleep 0.05; done
ctl() { "$bin/rheoctl" -s "$tmp/s" -q "$@" >/dev/null; }
ctl -f - <<'CMDS'
set-n 400
set-param seed=3
prepare
set-rate 0.01
set-switch on=rate low=0.003 high=0.006
run strain=8
CMDS
"$bin/rheoview" --socket "$tmp/s" --listen 127.0.0.1:0 --control >"$tmp/rv.out" 2>"$tmp/rv.err" &
pids+=($!)
url=
for _ in $(seq 100); do
    url=$(sed -n 's/^rheoview: \(http[^ ]*\) .*/\1/p' "$tmp/rv.out")
    [ -n "$url" ] && break
    sleep 0.05
done
coproc B { exec node "$root/tests/rheoview_cdp.js" "$(command -v chromium)" "$url" "$tmp/profile" 2>"$tmp/cdp.err"; }
pids+=("$B_PID")
read -r -t 60 -u "${B[0]}" line
[ "$line" = ready ]
ask() { printf '%s\n' "$1" >&"${B[1]}"; read -r -t 30 -u "${B[0]}" line; }
ctl wait
sleep 2
ctl set-stress 0.0035 time=3000 tau=5
sleep 2
ask "eval document.querySelector('input[value=time]').click()"
ask "eval document.getElementById('in-stress').value = '0.0035'; document.querySelector('[data-cmd=set-stress]').click()"
sleep 10
ask "eval document.getElementById('in-rate').value = '0.02'; document.querySelector('[data-cmd=set-rate]').click()"
sleep 2
ask "shot $out"
[ "$line" = ok ]
ask quit || true
echo "wrote $out"
