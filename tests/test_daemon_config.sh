# A daemon that behaves like one: settings from --config FILE (the long options' names as
# keys; the command line overrides them; a bad line is refused with its number), --author
# in H5MD recordings (and the fallback when $USER is empty), every `err` reply in the log
# with the client and the command, and a socket in a missing directory named as such.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_config "$1"

# rheod_fails ARGS...: runs a daemon that must refuse to start; sets RC and ERR (stderr)
REFUSALS=
rheod_fails() {
    ERR=$(timeout 20 "$DL_BIN/rheod" "$@" 2>&1 >/dev/null)
    RC=$?
    REFUSALS="$REFUSALS$ERR"
}

# ---- a socket in a directory that does not exist ----
rheod_fails --socket "$DL_TMP/no/such/dir/r.sock" --data-dir "$DL_TMP/d0"
dl_check "a socket in a missing directory: exit 1 ($RC)" test "$RC" = 1
dl_check "... says 'no such directory' ($ERR)" dl_has "$ERR" "no such directory"
dl_check "... not 'permission denied'" ! dl_has "$ERR" "permission denied"

# ---- bad configuration files: a message with the line, exit status 2 ----
mkdir -p "$DL_TMP/etc"
printf '# rheod settings\n\nthreads = 1\nfrobnicate = 3\n' >"$DL_TMP/etc/bad-key.conf"
rheod_fails --config "$DL_TMP/etc/bad-key.conf" --socket "$DL_TMP/x.sock"
dl_check "an unknown key: exit 2 ($RC)" test "$RC" = 2
dl_check "... the message has the file, line 4 and the key ($ERR)" \
    dl_has "$ERR" "bad-key.conf:4: unknown key 'frobnicate'"
printf 'socket = %s\nmax-n = lots\n' "$DL_TMP/x.sock" >"$DL_TMP/etc/bad-value.conf"
rheod_fails --config "$DL_TMP/etc/bad-value.conf"
dl_check "a bad value: exit 2 ($RC), line 2 named ($ERR)" \
    eval 'test "$RC" = 2 && dl_has "$ERR" "bad-value.conf:2: --max-n wants"'
printf 'socket %s\n' "$DL_TMP/x.sock" >"$DL_TMP/etc/no-eq.conf"
rheod_fails --config "$DL_TMP/etc/no-eq.conf"
dl_check "a line without '=': exit 2, line 1 named ($ERR)" \
    eval 'test "$RC" = 2 && dl_has "$ERR" "no-eq.conf:1: expected"'
printf 'help = 1\n' >"$DL_TMP/etc/flag.conf"
rheod_fails --config "$DL_TMP/etc/flag.conf" --socket "$DL_TMP/x.sock"
dl_check "an option without a value (help) is no key: exit 2 ($RC)" test "$RC" = 2
rheod_fails --config "$DL_TMP/etc/missing.conf" --socket "$DL_TMP/x.sock"
dl_check "a missing file: exit 1 ($RC), named ($ERR)" \
    eval 'test "$RC" = 1 && dl_has "$ERR" "missing.conf"'
dl_check "none of them left a socket" test ! -e "$DL_TMP/x.sock"

# ---- a good one: its values take effect, the command line wins ----
cat >"$DL_TMP/etc/rheod.conf" <<EOF
# where the sample lives
data-dir = $DL_TMP/cfgdata
max-n = 50          # small samples only
author = Ada Lovelace
max-data-bytes = 10M
EOF
dl_check "the daemon starts with --config" dl_start --config "$DL_TMP/etc/rheod.conf" || dl_finish
dl_check "the log says where the settings came from" \
    grep -q "settings from $DL_TMP/etc/rheod.conf" "$DL_TMP/daemon.log"
dl_open c
dl_cmd c "set-n 60"
dl_check "max-n = 50 from the file: set-n 60 refused" dl_prefix "$DL_REPLY" "err out-of-range"
dl_cmd c "set-n 40"
dl_cmd c "prepare"
dl_cmd c "record start authored.h5 every=10"
dl_check "record start" dl_prefix "$DL_REPLY" "ok"
dl_cmd c "run steps=20"
dl_cmd c "wait"
dl_cmd c "record stop"
dl_close c
# dl_start's --data-dir comes after --config's file on the command line: it wins
dl_check "the command line's --data-dir overrides the file's" test -f "$DL_TMP/data/authored.h5"
dl_check "... and the file's data-dir was not used" test ! -e "$DL_TMP/cfgdata/authored.h5"
author=$(h5dump -a /h5md/author/name "$DL_TMP/data/authored.h5" 2>/dev/null | grep -o '"[^"]*"' | tail -1)
dl_check "author = Ada Lovelace from the file is the recording's author/name ($author)" \
    test "$author" = '"Ada Lovelace"'

# ---- every err reply in the log: client, reply, command; control bytes cleaned ----
dl_open e
dl_cmd e "set-phi 0.79x"
dl_cmd e "frobnicate now"
dl_send_raw e 'status \001\033[31m\n'
dl_reply e
dl_close e
dl_check "the err of a bad number is logged with the command" \
    grep -qE "client [0-9]+ < err bad-argument phi: '0.79x' is not a number \(command: set-phi 0.79x\)" \
    "$DL_TMP/daemon.log"
dl_check "... an unknown command too" \
    grep -qE "client [0-9]+ < err unknown-command .*\(command: frobnicate now\)" "$DL_TMP/daemon.log"
dl_check "... a line with control bytes: logged with them as '?'" \
    grep -qE "< err not-ascii .*\(command: status \?\?\[31m\)" "$DL_TMP/daemon.log"
dl_check "... no control byte in the log" ! grep -qP '[\x00-\x08\x0b-\x1f\x7f]' "$DL_TMP/daemon.log"
long=$(head -c 3000 /dev/zero | tr '\0' 'x')
dl_open l
dl_cmd l "set-n $long"
dl_close l
line=$(grep "< err .*(command: set-n x" "$DL_TMP/daemon.log" | tail -1)
dl_check "a long command is logged clipped (${#line} bytes < 700) with '...'" \
    eval 'test -n "$line" && test "${#line}" -lt 700 && dl_has "$line" "...)"'
dl_stop

# ---- --author on the command line overrides the file; no $USER: the login name ----
dl_check "restart with --author on the command line" \
    dl_start --config "$DL_TMP/etc/rheod.conf" --author "B. Babbage" || dl_finish
dl_oneshot "set-n 30" prepare "record start cli.h5 every=10" "run steps=10" wait "record stop" >/dev/null
author=$(h5dump -a /h5md/author/name "$DL_TMP/data/cli.h5" 2>/dev/null | grep -o '"[^"]*"' | tail -1)
dl_check "--author wins over the file's author ($author)" test "$author" = '"B. Babbage"'
dl_stop
printf 'socket = %s\n' "$DL_SOCK" >"$DL_TMP/etc/plain.conf"
USER='' dl_check "a daemon with USER empty and no author" \
    dl_start --config "$DL_TMP/etc/plain.conf" || dl_finish
dl_check "... its environment has USER empty" \
    eval 'tr "\0" "\n" <"/proc/$DL_PID/environ" | grep -qx "USER="'
dl_oneshot "set-n 30" prepare "record start anon.h5 every=10" "run steps=10" wait "record stop" >/dev/null
author=$(h5dump -a /h5md/author/name "$DL_TMP/data/anon.h5" 2>/dev/null | grep -o '"[^"]*"' | tail -1)
login=$(id -un 2>/dev/null || echo unknown)
dl_check "... records the login name ($author, expected \"$login\")" test "$author" = "\"$login\""
dl_stop
rheod_fails --author "" --socket "$DL_TMP/x.sock"
dl_check "an empty --author is refused (exit $RC)" test "$RC" = 2
dl_check "no sanitizer report from the daemons that refused to start" \
    ! eval 'printf "%s\n" "$REFUSALS" | grep -qE "Sanitizer|runtime error:"'
dl_check "--help lists --config and --author" \
    eval '"$DL_BIN/rheod" --help | grep -q -- "--config FILE" && "$DL_BIN/rheod" --help | grep -q -- "--author NAME"'
dl_finish
