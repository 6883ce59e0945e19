#!/usr/bin/env bash
# rheoctl against scripted fake servers: how it reads what a daemon could send. Each case
# is one connection to a socat listener whose shell snippet writes a reply, possibly split
# across writes, with async lines in it, overlong, cut off, or not the protocol at all.
#
# usage: test_rheoctl_fake.sh BINDIR      (ctest passes the build's bin/ directory)
# Needs socat; without it every case is skipped (and the test passes). Ends with
# "test_rheoctl_fake: N passed, M failed"; exits non-zero when a check failed.
set -u

BIN=${1:?usage: test_rheoctl_fake.sh BINDIR}
R=$BIN/rheoctl
tmp=$(mktemp -d /tmp/rheoctl-fake.XXXXXX)
F=$tmp/f
passed=0
failed=0
spid=
trap '[ -z "$spid" ] || kill "$spid" 2> /dev/null; rm -rf "$tmp"' EXIT
unset RHEOD_SOCKET

if ! command -v socat > /dev/null 2>&1; then
    echo "     (socat not installed: fake-server cases skipped)"
    echo "test_rheoctl_fake: 0 passed, 0 failed"
    exit 0
fi
if [ ! -x "$R" ]; then
    echo "FAIL no rheoctl in $BIN"
    echo "test_rheoctl_fake: 0 passed, 1 failed"
    exit 1
fi

report() { # report STATUS DESCRIPTION
    if [ "$1" = 0 ]; then
        passed=$((passed + 1))
        echo "ok   $2"
    else
        failed=$((failed + 1))
        echo "FAIL $2"
        [ ! -s "$tmp/out" ] || head -c 300 "$tmp/out" | sed 's/^/     stdout: /'
        [ ! -s "$tmp/err" ] || head -c 300 "$tmp/err" | sed 's/^/     stderr: /'
    fi
}
is() {
    local desc=$1
    shift
    "$@"
    report $? "$desc"
}

# serve SNIPPET: a listener for one connection; the snippet's stdout is what the client
# reads; $request is the first line the client sent.
serve() {
    rm -f "$F"
    # The snippet goes in a file: socat would read quotes, commas and backslashes in it.
    # It starts once the request line ($request) has been read, as a daemon would.
    printf 'IFS= read -r request\n%s\n' "$1" > "$tmp/server.sh"
    socat UNIX-LISTEN:"$F",unlink-early EXEC:"bash $tmp/server.sh" 2> "$tmp/socat.err" &
    spid=$!
    for _ in $(seq 50); do
        [ -S "$F" ] && return
        sleep 0.05
    done
}
# client ARGS...: rheoctl --socket F ARGS (10 s at most), then the listener is reaped.
client() {
    timeout 10 "$R" --socket "$F" "$@" > "$tmp/out" 2> "$tmp/err" < /dev/null
    st=$?
    kill "$spid" 2> /dev/null
    wait "$spid" 2> /dev/null
    spid=
}
# case_ WANT DESC SNIPPET ARGS...: one case, checked for its exit status.
case_() {
    local want=$1 desc=$2 snippet=$3
    shift 3
    serve "$snippet"
    client "$@"
    [ "$st" = "$want" ]
    report $? "$desc (exit $st, want $want)"
}
out_is() { [ "$(cat "$tmp/out")" = "$1" ]; }

case_ 0 "reply split across writes" \
    "printf 'ok a='; sleep 0.2; printf '1 b'; sleep 0.1; printf '=2\n'" status
is "split reply printed whole" out_is "ok a=1 b=2"

case_ 0 "reply after async lines" \
    "printf 'data stress step=1 sxy=2\nevent note x=1\nok a=1\n'" status
is "async lines: not on stdout" out_is "ok a=1"
is "async lines: both on stderr" test "$(grep -c '^data stress\|^event note' "$tmp/err")" = 2

case_ 0 "async lines with -q" "printf 'event note x=1\nok a=1\n'" -q status
is "-q: nothing on stderr" test ! -s "$tmp/err"

TABLE="printf 'ok rows=3 cols=x,y bc=0.6\n1 2\ndata stress step=5\n3 4\n5 6\n'"
case_ 0 "table with a data line among its rows" "$TABLE" get-hist
is "table: header and three rows on stdout" out_is $'ok rows=3 cols=x,y bc=0.6\n1 2\n3 4\n5 6'
case_ 0 "table --get COLUMN" "$TABLE" get-hist --get y
is "--get y: one value per row" out_is $'2\n4\n6'
case_ 0 "table --get HEADER-KEY" "$TABLE" get-hist --get bc
is "--get bc: the header's value" out_is 0.6
case_ 0 "table --tsv" "$TABLE" get-hist --tsv
is "--tsv: column names, then rows" out_is $'x\ty\n1\t2\n3\t4\n5\t6'
case_ 0 "text reply (lines=K)" "printf 'ok lines=2\n# a -- one\n# b -- two\n'" help
is "text reply printed whole" test "$(wc -l < "$tmp/out")" = 3
case_ 0 "table of 0 rows" "printf 'ok rows=0 cols=x\n'" get-hist
is "table of 0 rows: just the header line" out_is "ok rows=0 cols=x"

case_ 0 "CRLF line ends" "printf 'ok a=1\r\n'" status --get a
is "CRLF: value without the CR" out_is 1

BIG=$(head -c 200000 /dev/zero | tr '\0' x)
case_ 0 "a 200 kB reply line" "printf 'ok v=%s\n' $BIG" status
is "200 kB line printed whole" test "$(wc -c < "$tmp/out")" = 200006
case_ 2 "a reply line over 1 MiB: refused" \
    "head -c 1100000 /dev/zero | tr '\\\\0' x; echo" status
is "overlong: the message says so" grep -q "longer than" "$tmp/err"

case_ 1 "err whose message holds '=' and blanks" \
    "printf 'err bad-argument bad pair  a==b here\n'" status
is "err line on stderr as sent" grep -qx "err bad-argument bad pair  a==b here" "$tmp/err"

case_ 2 "connection closed before the reply" "exit 0" status
is "closed: the message names the command" grep -q "closed the connection before replying to 'status'" "$tmp/err"
case_ 2 "connection closed in the middle of a line" "printf 'ok a='" status
is "closed mid-line: the message says so" grep -q "middle of a line" "$tmp/err"
case_ 2 "connection closed after 1 of 3 table rows" "printf 'ok rows=3 cols=x\n1\n'" get-hist
is "closed mid-table: the message says so" grep -q "after 1 of 3" "$tmp/err"
case_ 2 "not the protocol" "printf 'hello world\n'" status
is "not the protocol: the message says so" grep -q "expected a reply" "$tmp/err"
case_ 2 "bad table size" "printf 'ok rows=x cols=a\n'" get-hist

# A stopped and continued client still gets its reply.
serve "sleep 0.8; printf 'ok finished=1\n'"
timeout 10 "$R" --socket "$F" wait > "$tmp/out" 2> "$tmp/err" &
cpid=$!
sleep 0.2
kill -STOP "$cpid"
sleep 0.2
kill -CONT "$cpid"
wait "$cpid"
st=$?
kill "$spid" 2> /dev/null
wait "$spid" 2> /dev/null
spid=
is "SIGSTOP/SIGCONT during a wait: reply arrives (exit $st)" out_is "ok finished=1"

serve "sleep 5; printf 'ok\n'"
timeout 10 "$R" --socket "$F" wait > "$tmp/out" 2> "$tmp/err" &
cpid=$!
sleep 0.3
kill -INT "$cpid"
wait "$cpid"
st=$?
kill "$spid" 2> /dev/null
wait "$spid" 2> /dev/null
spid=
is "SIGINT during a wait: exit 130 (exit $st)" test "$st" = 130

STREAM="case \$request in 'subscribe stress every=1') ;; *) printf 'err bad-argument %s\n' \"\$request\"; exit;; esac
printf 'ok stream=stress every=1\n'
for i in 1 2 3 4 5; do printf 'data stress step=%d strain=0.%d sxy=1e-3\n' \$i \$i; done
printf 'data energy step=5 ekin=1\n'
printf 'data stress step=6 sxy=2e-3 extra=1\n'
printf 'event finished step=6\n'; sleep 2"
case_ 0 "follow --until-event finished" "$STREAM" follow stress every=1 --until-event finished
is "follow: header and six rows" test "$(wc -l < "$tmp/out")" = 7
is "follow: header from the first record" test "$(head -n 1 "$tmp/out")" = $'step\tstrain\tsxy'
is "follow: a missing key is nan, an extra key left out" \
    test "$(tail -n 1 "$tmp/out")" = $'6\tnan\t2e-3'
is "follow: the other stream and the event on stderr" \
    test "$(grep -c '^data energy\|^event finished' "$tmp/err")" = 2
case_ 0 "follow --count 3" "$STREAM" follow stress every=1 --count 3
is "follow --count 3: header and three rows" test "$(wc -l < "$tmp/out")" = 4
# Records that arrive before the reply to a --then command count, and may end the follow.
case_ 0 "follow --count 3: reached before the --then reply" \
    "printf 'ok stream=stress every=1\n'; IFS= read -r then
     for i in 1 2 3 4 5; do printf 'data stress step=%d sxy=1\n' \$i; done
     printf 'ok prog=run\n'; sleep 2" follow every=1 --count 3 --then "run steps=10"
is "follow --count 3 --then: header and three rows" test "$(wc -l < "$tmp/out")" = 4
case_ 2 "follow: stream ends without the event" \
    "printf 'ok\ndata stress step=1 sxy=1\n'" follow --until-event finished
is "follow cut off: the rows so far are kept" test "$(wc -l < "$tmp/out")" = 2
case_ 1 "follow: subscribe refused" "printf 'err bad-argument no stream\n'" follow nosuch

echo "test_rheoctl_fake: $passed passed, $failed failed"
[ "$failed" = 0 ]
