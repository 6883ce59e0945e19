# The daemon's life outside the protocol: command line, socket mode 0600, a live socket is
# not stolen, a stale one is replaced, a non-socket file is left alone, TCP only on
# loopback, the data directory, the log, SIGTERM and SIGINT during a run (exit 0, socket
# removed, clients told), shutdown while a client waits.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_lifecycle "$1"
R=$DL_BIN/rheod
kv() { dl_kv "$DL_REPLY" "$1"; }

# rheod_exit ARGS...: runs a daemon that must fail at once; prints its status, keeps stderr
rheod_exit() {
    timeout 20 "$R" "$@" >"$DL_TMP/out" 2>"$DL_TMP/err"
    echo $?
}

# ---- command line ----
dl_check "no --socket: exit 2" test "$(rheod_exit)" = 2
dl_check "no --socket: says so" grep -q -- "--socket PATH is required" "$DL_TMP/err"
dl_check "unknown option: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --frobnicate)" = 2
dl_check "--threads 0: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --threads 0)" = 2
dl_check "--threads x: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --threads x)" = 2
dl_check "--sim-cpus 99999: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --sim-cpus 99999)" = 2
dl_check "--sim-cpus 99999: says so" grep -q "processor" "$DL_TMP/err"
mine=$(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' /proc/self/status)
beyond=$(($(nproc --all) + 1))
dl_check "--sim-cpus $beyond (not on this machine): exit 2" \
    test "$(rheod_exit --socket "$DL_SOCK" --sim-cpus "$beyond")" = 2
for bad in x 1- 1,,2 3-1 -1; do
    dl_check "--sim-cpus '$bad' malformed: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --sim-cpus "$bad")" = 2
done
dl_check "--help: exit 0 with usage" test "$(rheod_exit --help)" = 0
dl_check "--help prints the usage" grep -q "usage: rheod --socket PATH" "$DL_TMP/out"
long=$DL_TMP/$(head -c 120 /dev/zero | tr '\0' s)
dl_check "socket path over 107 bytes: exit 2" test "$(rheod_exit --socket "$long")" = 2

# ---- TCP only on loopback ----
for addr in 0.0.0.0:0 8.8.8.8:7100 192.168.1.1:0 '[::]:0' '[2001:db8::1]:7100'; do
    dl_check "--tcp $addr refused: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --tcp "$addr")" = 2
    dl_check "--tcp $addr: the message says non-loopback" grep -q "non-loopback" "$DL_TMP/err"
done
dl_check "--tcp $addr: no socket file left behind" test ! -e "$DL_SOCK"
for addr in bogus 127.0.0.1 127.0.0.1:99999 127.0.0.1:-1 host:1; do
    dl_check "--tcp '$addr' malformed: exit 2" test "$(rheod_exit --socket "$DL_SOCK" --tcp "$addr")" = 2
done

# ---- a daemon with a permissive umask still makes an owner-only socket; TCP on loopback
old_umask=$(umask)
umask 000
dl_check "daemon with --tcp 127.0.0.1:0 starts (umask 000)" \
    dl_start --tcp 127.0.0.1:0 --data-dir "$DL_TMP/new/nested/data" --threads 2
umask "$old_umask"
dl_check "socket mode is 0600 even under umask 000" test "$(stat -c %a "$DL_SOCK")" = 600
dl_check "socket belongs to us" test "$(stat -c %u "$DL_SOCK")" = "$(id -u)"
dl_check "--data-dir created with its parents" test -d "$DL_TMP/new/nested/data"
port=$(sed -n 's/.*listening on tcp:127.0.0.1:\([0-9]*\).*/\1/p' "$DL_TMP/daemon.log" | tail -1)
dl_check "the log names the TCP port" test -n "$port"
dl_check "the TCP token file is 0600 even under umask 000" \
    test "$(stat -c %a "$DL_SOCK.token" 2>/dev/null)" = 600
out=$(printf 'auth %s\nstatus\n' "$(head -1 "$DL_SOCK.token")" |
    timeout 20 socat -t 20 - "TCP:127.0.0.1:$port" | sed -n '2p')
dl_check "TCP client gets a reply (after auth)" dl_prefix "$out" "ok state=empty "
dl_check "--threads 2 is in effect" test "$(dl_kv "$out" threads)" = 2

# ---- a live socket is not stolen; a TCP port in use is an error that leaves no file
dl_check "second daemon on the live socket: exit 1" test "$(rheod_exit --socket "$DL_SOCK")" = 1
dl_check "it says another daemon is listening" grep -q "another daemon is listening" "$DL_TMP/err"
dl_check "the first daemon still answers" dl_prefix "$(dl_oneshot status)" "ok state=empty "
other=$DL_TMP/other.sock
dl_check "TCP port in use: exit 1" test "$(rheod_exit --socket "$other" --tcp "127.0.0.1:$port")" = 1
dl_check "TCP port in use: its Unix socket is removed again" test ! -e "$other"
touch "$DL_TMP/plain"
dl_check "a plain file at the socket path: exit 1" test "$(rheod_exit --socket "$DL_TMP/plain")" = 1
dl_check "the plain file is left alone" test -f "$DL_TMP/plain"

# ---- SIGTERM during a run ----
dl_open a
dl_cmd a "set-n 500"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.05"
dl_cmd a "subscribe stress every=1000"
dl_cmd a "run forever"
dl_check "running before SIGTERM" dl_prefix "$DL_REPLY" "ok prog=run until=forever"
dl_open w
dl_cmd w "status"
dl_check "a second client sees state=running" test "$(kv state)" = running
dl_send w "wait"
for i in $(seq 1 200); do
    dl_cmd a "status"
    [ "$(kv waiters)" = 1 ] && break
    sleep 0.05
done
dl_check "status shows the waiting client" test "$(kv waiters)" = 1
kill -TERM "$DL_PID"
dl_wait_exit 20
dl_check "SIGTERM during a run: exit status 0 (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "SIGTERM: socket removed" test ! -e "$DL_SOCK"
dl_check "SIGTERM: no sanitizer report" dl_sanitizer_clean
dl_check "SIGTERM: logged" grep -q "SIGTERM received" "$DL_TMP/daemon.log"
dl_reply w 10
dl_check "the waiting client gets ok finished=0" dl_prefix "$DL_REPLY" "ok finished=0 "
dl_recv w 10
dl_check "then event shutdown" dl_prefix "$DL_LINE" "event shutdown step="
dl_check "the waiting client's connection is closed" ! dl_recv w 10
last=
while dl_recv a 10; do last=$DL_LINE; done
dl_check "the subscriber's last line is event shutdown, then EOF" dl_prefix "$last" "event shutdown "
dl_note "subscriber's last line: $last"
dl_close a
dl_close w

# ---- a stale socket (daemon killed with SIGKILL) is replaced ----
dl_start
{
    kill -KILL "$DL_PID"
    wait "$DL_PID"
} 2>/dev/null
DL_PID=
dl_check "after SIGKILL the socket file is left" test -S "$DL_SOCK"
cpu=${mine%%[,-]*} # the first processor this test may use
dl_check "a new daemon replaces the stale socket (--sim-cpus $cpu)" dl_start --sim-cpus "$cpu"
aff=$(for t in /proc/"$DL_PID"/task/*; do sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' "$t/status"; done)
dl_check "--sim-cpus $cpu: the simulation thread runs on processor $cpu only" \
    grep -qx "$cpu" <<<"$aff"
loop=$(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' /proc/"$DL_PID"/status)
if [ "$mine" = "$cpu" ]; then # one processor only: the loop shares it
    dl_check "--sim-cpus $cpu: the loop thread keeps the one processor ($loop)" test "$loop" = "$cpu"
else
    dl_check "--sim-cpus $cpu: the loop thread runs elsewhere ($loop of $mine)" \
        test -n "$loop" -a "$loop" != "$mine" -a "$loop" != "$cpu"
fi
dl_check "the log says the stale socket was removed" grep -q "removed the stale socket" "$DL_TMP/daemon.log"
dl_check "the log is appended, not truncated (two starts)" test "$(grep -c " ready (pid" "$DL_TMP/daemon.log")" -ge 3

# ---- SIGINT with nothing running ----
kill -INT "$DL_PID"
dl_wait_exit 20
dl_check "SIGINT: exit 0 (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "SIGINT: socket removed" test ! -e "$DL_SOCK"

# ---- shutdown from another client while one waits on a run ----
dl_start
dl_open a
dl_cmd a "set-n 300"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.01"
dl_cmd a "run steps=100000000"
dl_send a "wait"
dl_send a "status"
for i in $(seq 1 200); do
    dl_prefix "$(dl_oneshot status)" "ok state=running" &&
        [ "$(dl_kv "$(dl_oneshot status)" waiters)" = 1 ] && break
    sleep 0.05
done
out=$(dl_oneshot shutdown)
dl_check "shutdown from another client: ok" dl_prefix "$out" "ok shutdown=1 "
dl_reply a 10
dl_check "the waiter is answered finished=0" dl_prefix "$DL_REPLY" "ok finished=0 "
dl_recv a 10
dl_check "its held command is dropped; event shutdown follows" dl_prefix "$DL_LINE" "event shutdown "
dl_close a
dl_wait_exit 20
dl_check "exit 0 after shutdown (got $DL_EXIT)" test "$DL_EXIT" = 0
dl_check "socket removed" test ! -e "$DL_SOCK"
dl_check "no sanitizer report" dl_sanitizer_clean
dl_finish
