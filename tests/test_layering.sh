#!/usr/bin/env bash
# The daemon's boundary (daemon/engine.h, "Who writes what"), checked on the sources:
#  1. the loop thread's files (server.c, listen.c, queue.c) include no core/ header but the
#     shared error vocabulary (error.h), and they compile with nothing of core/ on the
#     include path but that one file;
#  2. engine.c names no handler or hook function: it calls the modules through the hook
#     table (daemon/engine_hooks.h);
#  3. no file of daemon/ but engine.c writes the engine's state (rhd_engine's and
#     rhd_peer's fields).
# Usage: test_layering.sh [BIN_DIR] (unused: the check reads the sources).
set -u
src=$(cd "$(dirname "$0")/.." && pwd)
cd "$src" || exit 1
cc=${CC:-cc}
if ! command -v "$cc" >/dev/null; then
    echo "SKIP: no C compiler ($cc)"
    exit 77
fi
read -ra uvflags <<<"$(pkg-config --cflags libuv 2>/dev/null)"
if ! printf '#include <uv.h>\n' | "$cc" "${uvflags[@]}" -fsyntax-only -x c - 2>/dev/null; then
    echo "SKIP: no libuv headers"
    exit 77
fi
fail=0
bad() {
    echo "FAIL: $*"
    fail=1
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

loop_files="daemon/server.c daemon/listen.c daemon/queue.c daemon/records.h"
# every folder of core/ (it may grow subfolders) on the path, as the build has them
core_inc=()
while IFS= read -r d; do core_inc+=("-I$d"); done < <(find core -type d)

# 1a. the headers they pull in, with core/ fully on the path
for f in $loop_files; do
    deps=$("$cc" -MM -x c -Idaemon -Iprotocol "${core_inc[@]}" "${uvflags[@]}" "$f" 2>"$tmp/err") ||
        {
            bad "$f: $cc -MM failed: $(cat "$tmp/err")"
            continue
        }
    core_deps=$(printf '%s\n' "$deps" | tr ' ' '\n' | grep '^core/' | grep -v '/error\.h$')
    [ -z "$core_deps" ] || bad "$f pulls in core/ headers:" "$core_deps"
done

# 1b. they compile with core/'s error.h alone in place of core/
err_h=$(find core -name error.h | head -n 1)
if [ -z "$err_h" ]; then
    mkdir "$tmp/inc" # the vocabulary has left core/: nothing of core/ at all
else
    mkdir "$tmp/inc" && cp "$err_h" "$tmp/inc/error.h"
fi
for f in daemon/server.c daemon/listen.c daemon/queue.c; do
    "$cc" -std=c11 -D_GNU_SOURCE -fsyntax-only -Idaemon -Iprotocol -I"$tmp/inc" "${uvflags[@]}" "$f" \
        2>"$tmp/err" || bad "$f does not compile without core/: $(head -n 5 "$tmp/err")"
done

# 2. the engine calls no handler by name (the dispatcher, commands.c, it may call)
named=$(grep -nE '\brhd_(cmd|stress|files|drive)_[a-z_]+ *\(|\brhd_answer_waits\b' daemon/engine.c)
[ -z "$named" ] || bad "engine.c calls handlers by name:
$named"

# 3. writes of the engine's fields outside engine.c (e->F = ..., e->F++, p->F = ... for
#    the fields of rhd_engine and rhd_peer, or a handler holding a subscription's address;
#    server.c's clients have fields of the same names but are no peers, so only the
#    simulation thread's files are read; e->sw, e->req and e->out are lent, engine.h)
efields='prog_active|paused|unstable|fresh|stats_strain0|nsubs|exiting|threads|sim|meas|peers|batched|batch_sent|msg_posted|q|cfg'
pfields='waiting|closing|stalled|nsubs|held|held_tail|src_dropped|batch'
assign='[[:space:]]*(=[^=]|\+\+|--|[-+*/|&]=)'
sim_files=$(ls daemon/cmd_*.c daemon/commands.c daemon/streams.c)
# shellcheck disable=SC2086 # a list of file names without blanks
writes=$(grep -nE "(\<e|->e)->($efields)$assign|(\<e|->e)->trouble\[[^]]*\]$assign|snprintf\((\<e|c->e)->trouble|->($pfields)$assign|->sub\[[^]]*\]\.[a-z_]+$assign|\<rhd_sub \*" $sim_files)
[ -z "$writes" ] || bad "the engine's state is written outside engine.c:
$writes"

[ "$fail" = 0 ] && echo "ok: the loop thread sees no core/ header; only engine.c writes the engine's state"
exit "$fail"
