# The daemon on a full disk (issue 15): its data directory is a 512 KiB tmpfs, mounted in a
# mount namespace of its own (unshare -rm: no root needed where user namespaces are allowed;
# where they are not, the test says so and exits 77).  A save that does not fit says "No
# space left on device", leaves no temporary file and no HDF5 object open (the daemon exits
# with 0 afterwards, no crash at exit, no sanitizer report); a recording that hits the full
# disk is announced with the number of samples its file really holds; the daemon goes on.
source "$(dirname "$0")/daemon_lib.sh"
real=$(cd "$1" 2>/dev/null && pwd)
wrap=$(mktemp -d /tmp/rheod-fulldisk-bin.XXXXXX)
trap 'rm -rf "$wrap"' EXIT
# a rheod that mounts the tmpfs on its --data-dir first, then becomes the real daemon (same
# pid: unshare and sh exec)
cat >"$wrap/rheod" <<EOF
#!/bin/sh
data=
prev=
for a in "\$@"; do
    [ "\$prev" = --data-dir ] && data=\$a
    prev=\$a
done
mkdir -p "\$data"
exec unshare -rm sh -c 'mount -t tmpfs -o size=512k rheod-test "\$0" && exec "\$@"' \\
    "\$data" "$real/rheod" "\$@"
EOF
chmod +x "$wrap/rheod"
probe=$(mktemp -d /tmp/rheod-fulldisk-probe.XXXXXX)
if ! unshare -rm sh -c 'mount -t tmpfs -o size=64k rheod-test "$0"' "$probe" 2>/dev/null; then
    rmdir "$probe"
    echo "test_daemon_full_disk: cannot mount a tmpfs in a user namespace here (unshare -rm): skipped"
    exit 77
fi
rmdir "$probe"
dl_init test_daemon_full_disk "$wrap"
trap 'dl_cleanup; rm -rf "$wrap"' EXIT
in_ns() { printf '/proc/%s/root%s' "$DL_PID" "$DL_TMP/data/$1"; } # the tmpfs, seen from here

dl_check "daemon starts on a 512 KiB tmpfs" dl_start || dl_finish
dl_open a
dl_cmd a "set-n 2000"
dl_cmd a "prepare"
dl_cmd a "save a.h5"
dl_check "save a.h5 fits: ok" dl_prefix "$DL_REPLY" "ok file=a.h5"
dl_cmd a "save b.h5"
dl_note "$DL_REPLY"
dl_check "save b.h5 does not fit: err io ... No space left on device" \
    dl_prefix "$DL_REPLY" "err io cannot write checkpoint 'b.h5': No space left on device"
left=$(find "$(in_ns "")" -maxdepth 1 -name '*.tmp.*' | wc -l)
dl_check "no temporary file left in the data directory ($left)" test "$left" = 0
dl_check "b.h5 does not exist" test ! -e "$(in_ns b.h5)"
dl_cmd a "save b.h5"
dl_check "a second try says the same" dl_has "$DL_REPLY" "No space left on device"
dl_cmd a "status"
dl_check "status answers after the failed saves" dl_prefix "$DL_REPLY" "ok state=ready"
dl_cmd a "load a.h5"
dl_check "the checkpoint that fitted loads" dl_prefix "$DL_REPLY" "ok file=a.h5"

# a recording that fills the disk (positions of 2000 disks every step), with a.h5 gone:
# its batch does not fit the space left.  Not what=all: the recorder reserves twice a first
# frame of every element up front (h5md.c, reserve), and with the periodic images and the
# velocities that no longer fits 512 KiB, so `record start` itself is refused
rm -f "$(in_ns a.h5)"
dl_cmd a "record start r.h5 every=1 what=stress,energy,positions"
dl_check "record start" dl_prefix "$DL_REPLY" "ok file=r.h5"
dl_cmd a "run steps=400"
stopped=
for i in $(seq 1 100); do
    dl_recv a 5 || break
    if dl_prefix "$DL_LINE" "event record-stopped"; then
        stopped=$DL_LINE
        break
    fi
done
dl_note "$stopped"
dl_check "event record-stopped says No space left on device" dl_has "$stopped" "No_space_left_on_device"
ev_samples=$(dl_kv "$stopped" samples)
in_file=$(h5dump -d /observables/strain/step -H "$(in_ns r.h5)" 2>/dev/null |
    sed -n 's/.*DATASPACE *SIMPLE { ( \([0-9]*\) ).*/\1/p')
dl_note "event samples=$ev_samples, the file's step dataset: ${in_file:-unreadable}"
dl_check "its samples= is what the file holds, not what was kept (${ev_samples} vs ${in_file:-0})" \
    test "$ev_samples" = "${in_file:-0}"
dl_cmd a "stop"
dl_cmd a "status"
dl_check "status answers after the recording stopped" dl_prefix "$DL_REPLY" "ok state="
dl_stop
dl_finish
