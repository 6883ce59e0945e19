# The Python client (client/python/rheod.py) against a live daemon: tests/python_client_test.py
# (a command's dict, errors with their word, follow() and its framing, wait(), tables, TCP),
# with each Python 3 found (numpy's path with one that has numpy), then the worked example of
# docs/python.md, extracted and run as it is, so that the doc stays true.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_python_client "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)

# the interpreters: python3 on the PATH, and the system's if it is another one
pythons=()
for p in python3 /usr/bin/python3; do
    q=$(command -v "$p" 2>/dev/null) || continue
    q=$(readlink -f "$q")
    dup=0
    for seen in "${pythons[@]}"; do [ "$(readlink -f "$seen")" = "$q" ] && dup=1; done
    [ $dup = 0 ] && "$p" -c 'import sys; sys.exit(sys.version_info < (3, 6))' 2>/dev/null &&
        pythons+=("$p")
done
if [ ${#pythons[@]} = 0 ]; then
    echo "test_python_client: no python3 (3.6 or later) here: skipped"
    exit 77
fi

port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])' 2>/dev/null)
[ -n "$port" ] || port=$((20000 + RANDOM % 20000))
dl_check "daemon starts (with --tcp 127.0.0.1:$port)" dl_start --tcp "127.0.0.1:$port" || dl_finish

for py in "${pythons[@]}"; do
    numpy=$("$py" -c 'import numpy; print("with numpy")' 2>/dev/null || echo "without numpy")
    dl_note "$py ($("$py" -c 'import sys; print(sys.version.split()[0])'), $numpy)"
    out=$(timeout 240 "$py" "$SRC/tests/python_client_test.py" "$DL_SOCK" "$port" 2>&1)
    rc=$?
    echo "$out" | sed 's/^/#    /'
    dl_check "tests/python_client_test.py under $py: all passed (exit $rc)" test $rc = 0
done

# ---- the worked example of docs/python.md: the block after <!-- example -->, run as is ----
awk '/<!-- example -->/ {take = 1; next}
     take && /^```python/ {inside = 1; next}
     inside && /^```/ {exit}
     inside {print}' "$SRC/docs/python.md" >"$DL_TMP/example.py"
dl_check "docs/python.md has the example block" test -s "$DL_TMP/example.py"
out=$(cd "$DL_TMP" && RHEOD_SOCKET=$DL_SOCK PYTHONPATH=$SRC/client/python \
    timeout 240 "${pythons[0]}" example.py 2>&1)
rc=$?
echo "$out" | tail -8 | sed 's/^/#    /'
dl_check "... it runs (exit $rc)" test $rc = 0
# what the doc shows as its output: the lines after <!-- output -->, up to the numbers
want=$(awk '/<!-- output -->/ {take = 1; next}
     take && /^```/ {if (inside) exit; inside = 1; next}
     inside {print}' "$SRC/docs/python.md")
miss=
while IFS= read -r line; do
    pre=${line%%...*}
    [ -z "$pre" ] && continue
    printf '%s\n' "$out" | grep -qF -- "$pre" || miss="$miss [$pre]"
done <<<"$want"
dl_check "... and prints what the doc shows (up to each '...')${miss:+: missing$miss}" \
    test -z "$miss" -a -n "$want"
dl_stop
dl_finish
