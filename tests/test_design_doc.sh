# docs/design.md stays true to the tree: every file path it names (a word with a / in
# backquotes or in a table row, e.g. `daemon/queue.c`) exists, so a file that moves or goes
# takes the doc with it.  And the doc names the pieces it promises: the two queues, the
# engine, the command, stream and hook tables.  Needs no daemon ($1 is not used).
set -uo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd) || exit 1
DOC=$SRC/docs/design.md
pass=0 fail=0
check() { # check DESCRIPTION COMMAND...
    if "${@:2}"; then
        pass=$((pass + 1))
        echo "ok - $1"
    else
        fail=$((fail + 1))
        echo "FAIL - $1"
    fi
}

check "docs/design.md exists" test -f "$DOC"
# the paths: backquoted words of the form dir/.../name.ext (the ASCII diagram's bare
# names such as server.c are read in the text around it, which names them in full)
mapfile -t paths < <(grep -oE '`[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)+`' "$DOC" | tr -d '`' | sort -u)
check "docs/design.md names files (${#paths[@]})" test "${#paths[@]}" -ge 20
for p in "${paths[@]}"; do
    check "docs/design.md: $p exists" test -e "$SRC/$p"
done
for f in daemon/queue.c daemon/engine.c daemon/commands.c daemon/streams.c \
    daemon/engine_hooks.h daemon/records.h daemon/server.c; do
    check "docs/design.md describes $f" grep -q "\`$f\`" "$DOC"
done
check "docs/design.md has its diagram" grep -q '^  +-.*loop thread' "$DOC"
echo "test_design_doc: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
