# What a local user can put in the data directory, and small truths of the messages
# (issue 15): a FIFO named by import-lammps or load is refused at once and every client
# keeps getting answers; a LAMMPS file whose box or coordinates no other command would make
# is refused and the sample stays as it was; stale NAME.tmp.PID files of dead processes are
# removed at start (only those: not a live rheod's, not other names, not links); set-phi
# 1e-400 says underflow; get-param with a name twice is refused.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_hostile_files "$1"
kv() { dl_kv "$DL_REPLY" "$1"; }
data=$DL_TMP/data
mkdir -p "$data/sub"

# ---- stale temporary files, made before the daemon starts ----
sleep 0 &
dead=$!
wait "$dead"
while kill -0 "$dead" 2>/dev/null; do dead=$((dead + 1)); done
cp "$(command -v sleep)" "$DL_TMP/rheod" # a live process named rheod
"$DL_TMP/rheod" 60 &
live=$!
sleep 60 &
other=$!
touch "$data/a.h5.tmp.$dead" "$data/sub/b.data.tmp.$dead" "$data/c.h5.tmp.$other" \
    "$data/d.h5.tmp.$live" "$data/notes.tmp.txt" "$data/e.h5.tmp.12ab" "$data/keep.h5"
ln -s /etc/hostname "$data/g.h5.tmp.$dead"

dl_check "daemon starts" dl_start || dl_finish
dl_check "a stale NAME.tmp.PID (dead process) removed" test ! -e "$data/a.h5.tmp.$dead"
dl_check "one in a subdirectory removed" test ! -e "$data/sub/b.data.tmp.$dead"
dl_check "one of a live process that is not rheod removed" test ! -e "$data/c.h5.tmp.$other"
dl_check "one of a live rheod kept" test -e "$data/d.h5.tmp.$live"
dl_check "other names kept (notes.tmp.txt, e.h5.tmp.12ab, keep.h5)" \
    test -e "$data/notes.tmp.txt" -a -e "$data/e.h5.tmp.12ab" -a -e "$data/keep.h5"
dl_check "a symbolic link of that name kept, its target untouched" \
    test -L "$data/g.h5.tmp.$dead" -a -e /etc/hostname
dl_check "each removal logged" test "$(grep -c 'removed the stale temporary file' "$DL_TMP/daemon.log")" = 3
grep 'stale temporary' "$DL_TMP/daemon.log" | head -1 | sed 's/^/#    /'
kill "$live" "$other" 2>/dev/null
wait "$live" "$other" 2>/dev/null

dl_open a
dl_open b
dl_cmd a "set-n 300"
dl_cmd a "prepare"
dl_cmd a "export-lammps good.data"
dl_check "export-lammps" dl_prefix "$DL_REPLY" "ok file=good.data"

# ---- FIFOs ----
mkfifo "$data/f.data"
dl_cmd a "import-lammps f.data" 10
dl_check "import-lammps of a FIFO: err io at once, says so" \
    dl_prefix "$DL_REPLY" "err io f.data is not a regular file"
dl_cmd b "status" 10
dl_check "another client's status answers" dl_prefix "$DL_REPLY" "ok state=ready"
mkfifo "$data/f.h5"
dl_cmd a "load f.h5" 10
dl_check "load of a FIFO: err io at once" dl_prefix "$DL_REPLY" "err io 'f.h5' is not a usable checkpoint: not a regular file"
dl_cmd a "save f.h5" 10
dl_check "save onto a FIFO's name: ok, a regular file now" dl_prefix "$DL_REPLY" "ok file=f.h5"
dl_check "f.h5 is a regular file" test -f "$data/f.h5" -a ! -p "$data/f.h5"
mkfifo "$data/r.h5"
dl_cmd a "record start r.h5" 10
dl_check "record start onto a FIFO's name: err io at once (a recording never replaces a file)" \
    dl_prefix "$DL_REPLY" "err io 'r.h5' exists"
mkfifo "$data/x.data"
dl_cmd a "export-lammps x.data" 10
dl_check "export-lammps onto a FIFO's name: ok, a regular file now" test -f "$data/x.data" -a ! -p "$data/x.data"

# ---- configurations no command would make ----
dl_cmd a "status"
L0=$(kv L)
sed 's/^0 [0-9.e+-]* xlo xhi$/0 1e300 xlo xhi/; s/^0 [0-9.e+-]* ylo yhi$/0 1e300 ylo yhi/' \
    "$data/good.data" >"$data/huge.data"
dl_cmd a "import-lammps huge.data"
dl_check "a 1e300 box: err out-of-range naming phi" dl_prefix "$DL_REPLY" "err out-of-range huge.data: "
dl_check "  (the message names phi)" dl_has "$DL_REPLY" "phi="
awk '/^Atoms/ {a = 1} a && NF == 7 && !done {$5 = "1e308"; done = 1} {print}' \
    "$data/good.data" >"$data/far.data"
dl_cmd a "import-lammps far.data"
dl_check "a coordinate at 1e308: err out-of-range" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "status"
dl_check "the sample is as it was (L=$L0)" test "$(kv L)" = "$L0"
dl_cmd a "import-lammps good.data"
dl_check "the good file still imports" dl_prefix "$DL_REPLY" "ok file=good.data n=300"

# ---- a damaged checkpoint, refused again and again ----
dl_cmd a "save g.h5"
addr=$(h5ls -v "$data/g.h5/state/x" 2>/dev/null | sed -n 's/.*Location: *1:\([0-9]*\).*/\1/p')
cp "$data/g.h5" "$data/b.h5"
off=$((addr + 20))
byte=$(od -An -tu1 -j "$off" -N1 "$data/b.h5" | tr -d ' ')
# shellcheck disable=SC2059 # the format is one octal escape: the flipped byte itself
printf "\\$(printf '%03o' $((byte ^ 16)))" | dd of="$data/b.h5" bs=1 seek="$off" conv=notrunc 2>/dev/null
dl_cmd a "load b.h5"
dl_check "one bit set in the object header of state/x: err io" dl_prefix "$DL_REPLY" "err io 'b.h5' is not a usable checkpoint"
dl_note "$DL_REPLY"
for i in $(seq 1 50); do dl_cmd a "load b.h5"; done # the allocator's and HDF5's free lists
r0=$(dl_rss)
for i in $(seq 1 200); do dl_cmd a "load b.h5"; done
r1=$(dl_rss)
dl_note "RSS after 50 refused loads and after 200 more: $r0 kB, $r1 kB"
if ldd "$DL_BIN/rheod" 2>/dev/null | grep -q libasan; then
    dl_note "RSS not compared under ASan (its quarantine grows with every free); LeakSanitizer checks at exit"
else
    dl_check "200 refused loads: RSS grows by less than 128 kB ($((r1 - r0)) kB)" test $((r1 - r0)) -lt 128
fi
dl_cmd a "load g.h5"
dl_check "the good checkpoint loads after them" dl_prefix "$DL_REPLY" "ok file=g.h5"

# ---- messages ----
dl_cmd a "set-phi 1e-400"
dl_check "set-phi 1e-400: err out-of-range ... underflows" dl_prefix "$DL_REPLY" "err out-of-range "
dl_check "  (says underflows, not overflows)" dl_has "$DL_REPLY" "underflows"
dl_cmd a "set-phi 1e400"
dl_check "set-phi 1e400: overflows" dl_has "$DL_REPLY" "overflows"
dl_cmd a "get-param dt dt"
dl_check "get-param dt dt: err bad-argument (no duplicate key in a reply)" dl_prefix "$DL_REPLY" "err bad-argument "
dl_cmd a "get-param dt mu"
dl_check "get-param dt mu" dl_prefix "$DL_REPLY" "ok dt=0.01 mu=1 step="
dl_stop
dl_check "HDF5 closes cleanly at exit (no 'infinite loop closing library')" \
    ! grep -q "infinite loop closing library" "$DL_TMP/daemon.err"
dl_finish
