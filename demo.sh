#!/usr/bin/env bash
# rheod's main job: sets up and builds rheod, starts the daemon on a temporary socket, runs
# the default protocol (a flow curve of the paper's suspension at phi = 0.79, N = 500,
# shear rates 1e-2 .. 1e-4), prints its table and writes its plot to out/flow-curve.png,
# then stops the daemon.  A few minutes on two cores.
# ./demo.sh --view also serves the live view (rheoview) on 127.0.0.1:${VIEW_PORT:-7180}.
set -euo pipefail
cd "$(dirname "$0")"
view=0
[ "${1:-}" = --view ] && view=1
scripts/setup.sh

mkdir -p out
tmp=$(mktemp -d /tmp/rheod-demo.XXXXXX)
sock="$tmp/rheod.sock"
build/bin/rheod --socket "$sock" --data-dir out --log "$tmp/rheod.log" &
pid=$!
vpid=
cleanup() {
    [ -z "$vpid" ] || kill "$vpid" 2>/dev/null || true
    build/bin/rheoctl --socket "$sock" shutdown >/dev/null 2>&1 || kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    rm -rf "$tmp"
}
trap cleanup EXIT
for _ in $(seq 100); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || { echo "demo: rheod did not start" >&2; cat "$tmp/rheod.log" >&2; exit 1; }
if [ $view = 1 ]; then
    build/bin/rheoview --socket "$sock" --listen "127.0.0.1:${VIEW_PORT:-7180}" &
    vpid=$!
    sleep 0.5
    echo "== the live view: open http://127.0.0.1:${VIEW_PORT:-7180}/ in a browser"
fi

echo "== flow curve: phi=0.79, N=500 (the table: out/flow-curve/flow-curve.tsv)"
client/protocols/flow-curve.sh --socket "$sock" --phi 0.79 --n 500 \
    --rates "1e-2 3e-3 1e-3 3e-4 1e-4" --skip-strain 1 --measure-strain 2 --max-rounds 2 \
    --out out/flow-curve
echo
column -t out/flow-curve/flow-curve.tsv 2>/dev/null || cat out/flow-curve/flow-curve.tsv
cp out/flow-curve/flow-curve.png out/flow-curve.png 2>/dev/null || true
echo
echo "plot: out/flow-curve.png"
