# TCP that does not give the daemon away: a TCP connection must `auth TOKEN` before
# anything else runs (the token: a new one in SOCKET.token, mode 0600, or --token-file); a
# wrong token closes it; a line that looks like HTTP (a request line, a header) closes it at
# once and nothing after it runs - an HTTP POST whose body holds commands writes no file.
# rheoctl and the protocol scripts send the token.  The Unix socket needs none.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_tcp "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)

port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])' 2>/dev/null)
[ -n "$port" ] || port=$((20000 + RANDOM % 20000))
dl_check "daemon starts with --tcp 127.0.0.1:$port" dl_start --tcp "127.0.0.1:$port" || dl_finish
TOK=$DL_SOCK.token

# tcp LINE...: one TCP connection sending the lines; prints what comes back until the
# daemon closes (or 5 s of silence)
tcp() {
    printf '%s\n' "$@" | timeout 20 socat -t 5 - "TCP:127.0.0.1:$port" 2>/dev/null
}

dl_check "the token file is beside the socket" test -f "$TOK"
dl_check "... owner-only (mode $(stat -c %a "$TOK"))" test "$(stat -c %a "$TOK")" = 600
token=$(head -1 "$TOK")
dl_check "... 64 hex digits" eval '[[ "$token" =~ ^[0-9a-f]{64}$ ]]'
dl_check "the log names the token file" grep -q "authenticate with the token in $TOK" "$DL_TMP/daemon.log"

dl_oneshot "set-n 100" prepare >/dev/null

"$DL_BIN/rheod" --socket "$DL_SOCK" --data-dir "$DL_TMP/data" --tcp 127.0.0.1:0 \
    --log "$DL_TMP/second.log" 2>/dev/null
rc=$?
dl_check "a second daemon on the same socket exits 1 ($rc)" test $rc = 1
dl_check "... and leaves the first one's token as it was" test "$(head -1 "$TOK")" = "$token"

# ---- before auth nothing runs ----
out=$(tcp status "save noauth.h5" "shutdown")
dl_check "TCP without auth: every command gets err auth-required ($(echo "$out" | head -1 | cut -c1-60))" \
    test "$(echo "$out" | grep -c '^err auth-required ')" = 3
dl_check "... and nothing ran: no file" test ! -e "$DL_TMP/data/noauth.h5"
dl_check "... the daemon still runs" dl_prefix "$(dl_oneshot status)" "ok state="

out=$(tcp "auth 0000000000000000000000000000000000000000000000000000000000000000" "save wrong.h5")
dl_check "a wrong token: err forbidden" dl_prefix "$out" "err forbidden wrong token"
dl_check "... and the connection is closed: one line only" test "$(echo "$out" | wc -l)" = 1
dl_check "... the next line did not run" test ! -e "$DL_TMP/data/wrong.h5"
out=$(tcp "auth" "status")
dl_check "auth without a token: refused and closed" \
    eval 'dl_prefix "$out" "err forbidden" && test "$(echo "$out" | wc -l)" = 1'

# ---- HTTP: closed at once, nothing after it runs ----
out=$(printf 'POST / HTTP/1.1\r\nHost: 127.0.0.1:%s\r\nContent-Type: text/plain\r\nContent-Length: 25\r\n\r\nstatus\nsave via_http.h5\n' "$port" |
    timeout 20 socat -t 5 - "TCP:127.0.0.1:$port" 2>/dev/null)
dl_check "an HTTP POST gets no reply at all ('${out:0:60}')" test -z "$out"
dl_check "... its body did not run: no via_http.h5" test ! -e "$DL_TMP/data/via_http.h5"
dl_check "... logged as a likely cross-protocol attack" \
    grep -q "looks like HTTP: likely a cross-protocol attack" "$DL_TMP/daemon.log"
out=$(tcp "GET / HTTP/1.0" "auth $token" "save via_get.h5")
dl_check "an HTTP GET, even with the token after it: no reply, nothing runs" \
    eval 'test -z "$out" && test ! -e "$DL_TMP/data/via_get.h5"'
out=$(tcp "auth $token" "Host: evil.example" "save after_host.h5")
dl_check "a header line after auth closes too (at most the auth reply came: '${out:0:20}')" \
    eval 'test -z "$(printf "%s" "$out" | grep -v "^ok auth=1")"'
dl_check "... and the save behind it did not run" test ! -e "$DL_TMP/data/after_host.h5"

# ---- with the token ----
out=$(tcp "auth $token" status "save tcp.h5")
dl_check "auth with the token: ok auth=1" dl_prefix "$out" "ok auth=1"
dl_check "... then commands run" eval 'echo "$out" | grep -q "^ok state=" && test -f "$DL_TMP/data/tcp.h5"'
dl_check "the token never reaches the log" ! grep -q "$token" "$DL_TMP/daemon.log"
out=$(dl_oneshot "auth nope" status)
dl_check "Unix socket: a wrong auth is refused, the connection goes on" \
    eval 'dl_prefix "$out" "err forbidden" && echo "$out" | grep -q "^ok state="'
out=$(dl_oneshot "auth $token")
dl_check "Unix socket: the right token is ok too" dl_prefix "$out" "ok auth=1"

# ---- rheoctl and the scripts send it ----
RC=$DL_BIN/rheoctl
if [ -x "$RC" ]; then
    dl_check "rheoctl --tcp finds the token beside --socket" \
        eval '"$RC" --socket "$DL_SOCK" --tcp "127.0.0.1:$port" status | grep -q "^ok state="'
    dl_check "rheoctl --tcp --token-file" \
        eval '"$RC" --tcp "127.0.0.1:$port" --token-file "$TOK" status | grep -q "^ok state="'
    echo "0123456789abcdef0123" >"$DL_TMP/bad.token"
    "$RC" --tcp "127.0.0.1:$port" --token-file "$DL_TMP/bad.token" status >/dev/null 2>"$DL_TMP/rc.err"
    rc=$?
    dl_check "rheoctl with a wrong token fails (exit $rc, 2 = connection)" test $rc = 2
    dl_check "... saying the daemon refused it" grep -q "refused the token" "$DL_TMP/rc.err"
    got=$(cd "$DL_TMP" && RHEOCTL=$RC bash -c 'source "$1/client/protocols/common.sh"
        common_option --tcp "127.0.0.1:$2"; common_option --token-file "$3"; connect; get state status' \
        _ "$SRC" "$port" "$TOK")
    dl_check "the protocol scripts' ctl speaks TCP with --token-file (state=$got)" \
        test "$got" = ready
else
    dl_note "no rheoctl in $DL_BIN: its checks skipped"
fi
dl_stop
dl_check "the generated token file is removed at exit" test ! -e "$TOK"

# ---- --token-file ----
printf 'my-own-token-0123456789\n' >"$DL_TMP/own.token"
chmod 644 "$DL_TMP/own.token"
"$DL_BIN/rheod" --socket "$DL_SOCK" --data-dir "$DL_TMP/data" --tcp "127.0.0.1:$port" \
    --token-file "$DL_TMP/own.token" --log "$DL_TMP/refused.log" 2>"$DL_TMP/refused.err"
rc=$?
dl_check "a token file that others may read is refused (exit $rc)" test $rc = 1
dl_check "... saying so" grep -q "group or others may access it" "$DL_TMP/refused.err"
chmod 600 "$DL_TMP/own.token"
dl_check "with a 0600 --token-file the daemon starts" \
    dl_start --tcp "127.0.0.1:$port" --token-file "$DL_TMP/own.token"
dl_check "... and writes no token of its own" test ! -e "$TOK"
out=$(tcp "auth my-own-token-0123456789" status)
dl_check "... its token is the file's" eval 'dl_prefix "$out" "ok auth=1" && echo "$out" | grep -q "^ok state="'
dl_stop
dl_check "the given token file stays" test -f "$DL_TMP/own.token"

dl_check "a daemon without --tcp starts" dl_start || dl_finish
dl_check "... it writes no token file" test ! -e "$TOK"
out=$(dl_oneshot "auth my-own-token-0123456789" status)
dl_check "... auth there: err bad-state (no token), the connection goes on" \
    eval 'dl_prefix "$out" "err bad-state" && echo "$out" | grep -q "^ok state="'
dl_stop
dl_finish
