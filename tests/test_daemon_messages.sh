# What the daemon tells clients about files: names relative to the data directory, never
# where that directory is (docs/files.md) - in errors of save/record/export, when the data
# directory has gone, and in the `event record-stopped` every client gets; and `record
# start`'s default every= is the one docs/protocol.md states.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_messages "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
DOC=$SRC/docs/protocol.md

# a data directory whose path is longer than the 200 bytes the core quotes of a path
LONG=$DL_TMP/$(printf 'd%.0s' $(seq 1 120))/$(printf 'e%.0s' $(seq 1 120))/data
dl_check "daemon starts with a data directory of ${#LONG} bytes" dl_start --data-dir "$LONG" ||
    dl_finish
ABS=$(realpath "$LONG")

# no_dir LINE: the line names no part of the data directory's path (its first 24 bytes on)
no_dir() {
    ! dl_has "$1" "$DL_TMP" && ! dl_has "$1" "${ABS:0:24}"
}

dl_open c
dl_cmd c "set-n 100"
dl_cmd c "prepare"

# ---- record start's default ----
doc_every=$(awk '/^### `record`/ { f = 1 } f && /default [0-9]+/ {
        match($0, /every `K` steps \(default [0-9]+/); s = substr($0, RSTART, RLENGTH)
        sub(/.*default /, "", s); print s; exit }' "$DOC")
dl_cmd c "record start dflt.h5"
dl_check "record start without every= is accepted" dl_prefix "$DL_REPLY" "ok file=dflt.h5"
dl_check "its every ($(dl_kv "$DL_REPLY" every)) is the documented default (${doc_every:-none})" \
    test -n "$doc_every" -a "$(dl_kv "$DL_REPLY" every)" = "$doc_every"
dl_cmd c "record stop"

# ---- errors name the file as the client did ----
dl_cmd c "save nodir/a.h5"
dl_check "save into a missing directory: err io" dl_prefix "$DL_REPLY" "err io"
dl_check "... naming the file, not the data directory: '${DL_REPLY:0:120}'" no_dir "$DL_REPLY"
dl_check "... it names the client's name" dl_has "$DL_REPLY" "nodir/a.h5"
longname=$(printf 'n%.0s' $(seq 1 200))/x.h5
dl_cmd c "save $longname"
dl_check "save of a long name into a missing directory: err" dl_prefix "$DL_REPLY" "err"
dl_check "... no part of the data directory in it" no_dir "$DL_REPLY"
dl_cmd c "record start nodir/r.h5"
dl_check "record into a missing directory: err io, no data directory in it" \
    eval 'dl_prefix "$DL_REPLY" "err io" && no_dir "$DL_REPLY"'
dl_cmd c "export-lammps nodir/a.data"
dl_check "export-lammps into a missing directory: err io, no data directory in it" \
    eval 'dl_prefix "$DL_REPLY" "err io" && no_dir "$DL_REPLY"'

# ---- the data directory has gone ----
rm -rf "$ABS"
dl_cmd c "save gone.h5"
dl_check "save with the data directory gone: err io" dl_prefix "$DL_REPLY" "err io"
dl_check "... naming no data directory: '${DL_REPLY:0:120}'" no_dir "$DL_REPLY"
mkdir -p "$ABS"
dl_close c
dl_stop

# a second daemon, for a recording that fails: the recorder reserves its space before
# HDF5 writes (issue 15, item 2), so the file size limit stops it cleanly and the daemon
# still exits 0
dl_check "a second daemon starts" dl_start --data-dir "$LONG" || dl_finish
dl_open c
dl_cmd c "set-n 100"
dl_cmd c "prepare"
# ---- a recording that hits a write error: the event every client gets ----
# RLIMIT_FSIZE (soft, so that it can be lifted again): a write past it fails with EFBIG
# (SIGXFSZ is ignored, not fatal)
dl_cmd c "record start big.h5 every=1 what=all"
dl_check "record start big.h5" dl_prefix "$DL_REPLY" "ok file=big.h5"
dl_check "the file size limit is set on the daemon" prlimit --fsize=262144:unlimited --pid "$DL_PID"
dl_open o # another client hears the event too
dl_cmd o "status"
dl_cmd c "set-rate 0.01"
dl_cmd c "run steps=2e5"
ev=
for i in $(seq 1 100); do
    dl_recv o 10 || break
    case "$DL_LINE" in "event record-stopped "*)
        ev=$DL_LINE
        break
        ;;
    esac
done
prlimit --fsize=unlimited:unlimited --pid "$DL_PID"
dl_check "the recording stops on the write error: event record-stopped" test -n "$ev"
dl_check "... for another client too, naming no data directory: '${ev:0:160}'" no_dir "$ev"
dl_check "... with the file's name" dl_has "$ev" "file=big.h5"
dl_cmd c "stop"
dl_cmd c "status"
dl_check "the daemon lives on after the write error" dl_prefix "$DL_REPLY" "ok state="

dl_close c
dl_close o
dl_oneshot shutdown >/dev/null 2>&1
dl_wait_exit 30
dl_check "the second daemon stops, its socket removed" test ! -e "$DL_SOCK"
dl_check "... with exit status 0 after the failed recording (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_finish
