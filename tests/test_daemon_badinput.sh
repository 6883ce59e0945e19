# Every kind of bad input, each followed by a check that the sample still answers the same
# (same state, step and statistics as before): malformed commands and numbers, absurd
# parameters, wrong arity and keys, overlong lines, NUL bytes and binary junk, framing
# oddities (split lines, CRLF, blank lines, a last line without LF).
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_badinput "$1"

dl_check "daemon starts" dl_start || dl_finish
dl_open a
kv() { dl_kv "$DL_REPLY" "$1"; }

dl_cmd a "set-n 300"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.02"
dl_cmd a "run steps=100"
dl_cmd a "wait"
dl_check "baseline: a sample at step 100" test "$(kv step)" = 100
dl_cmd a "get-stress"
base_stress=$DL_REPLY
dl_cmd a "get-param"
base_param=$DL_REPLY

# the sample is exactly as it was
unchanged() {
    dl_cmd a "status" && [ "$(kv state)/$(kv step)" = "ready/100" ] || return 1
    dl_cmd a "get-stress" && [ "$DL_REPLY" = "$base_stress" ] || return 1
    dl_cmd a "get-param" && [ "$DL_REPLY" = "$base_param" ]
}

# bad DESCRIPTION LINE CODE [MESSAGE-PART]
bad() {
    dl_cmd a "$2"
    dl_check "$1: err $3" dl_prefix "$DL_REPLY" "err $3 "
    if [ -n "$4" ]; then dl_check "$1: the message says '$4'" dl_has "$DL_REPLY" "$4"; fi
    dl_check "$1: sample unchanged" unchanged
}
# badraw DESCRIPTION PRINTF-FORMAT CODE: bytes sent as they are
badraw() {
    dl_send_raw a "$2"
    dl_reply a
    dl_check "$1: err $3" dl_prefix "$DL_REPLY" "err $3 "
    dl_check "$1: sample unchanged" unchanged
}

bad "set-phi 0.79x" "set-phi 0.79x" bad-argument "'0.79x' is not a number"
bad "set-phi 2" "set-phi 2" out-of-range "outside [0.0001, 0.95]"
bad "set-phi -0" "set-phi -0" out-of-range
bad "set-phi with no value" "set-phi" bad-argument "usage: set-phi PHI"
bad "set-phi 1 2" "set-phi 1 2" bad-argument "usage"
bad "set-n -5" "set-n -5" out-of-range "outside [1, 2e+07]"
bad "set-n 2.5" "set-n 2.5" bad-argument "whole number"
bad "set-n 1e400" "set-n 1e400" out-of-range "overflows"
bad "set-param dt=1e9" "set-param dt=1e9" out-of-range "outside"
bad "set-param n=1e30" "set-param n=1e30" out-of-range
bad "set-param seed=-1" "set-param seed=-1" out-of-range
bad "set-param with an unknown key (all or nothing)" "set-param dt=0.001 bogus=1" bad-argument "unknown parameter 'bogus'"
bad "set-param r_small > r_large (cross check)" "set-param r_small=0.8" out-of-range "must not exceed"
bad "set-param mass=brick" "set-param mass=brick" bad-argument "disc|sphere"
bad "set-param without pairs" "set-param" bad-argument "usage"
bad "set-param with a word" "set-param dt" bad-argument
bad "set-param dt=nan" "set-param dt=nan" bad-argument
bad "set-rate 11" "set-rate 11" out-of-range "[-10, 10]"
bad "set-rate nan" "set-rate nan" bad-argument
bad "set-rate inf" "set-rate inf" bad-argument
bad "set-rate 0x10" "set-rate 0x10" bad-argument
bad "set-rate ' 1' (no blanks inside numbers)" "set-rate 1,5" bad-argument
bad "run with no length" "run" bad-argument "usage: run strain=S|steps=K|time=T|forever"
bad "run strain=-1" "run strain=-1" out-of-range "outside (0, 1e+09]"
bad "run steps=1e30" "run steps=1e30" out-of-range "steps=1e30 outside [1, 1e+15]"
bad "run steps=2.5" "run steps=2.5" bad-argument "whole number"
bad "run steps=0" "run steps=0" out-of-range
bad "run time=0" "run time=0" out-of-range
bad "run with two lengths" "run steps=10 strain=1" bad-argument "only one"
bad "run forever with a length" "run forever steps=10" bad-argument
bad "run sometimes" "run sometimes" bad-argument
bad "run with an unknown key" "run speed=3" bad-argument "unknown key 'speed'"
bad "run with a repeated key" "run steps=1 steps=2" bad-argument "duplicate key"
bad "ramp-shear with one rate" "ramp-shear 0.1" bad-argument "usage"
bad "ramp-shear cubic" "ramp-shear 0.1 0.2 steps=10 cubic" bad-argument "neither lin nor log"
bad "ramp-stress cubic" "ramp-stress 1e-4 1e-3 time=10 cubic" bad-argument "neither lin nor log (usage: ramp-stress"
bad "ramp-shear without a length" "ramp-shear 0.1 0.2" bad-argument
bad "ramp-shear log from 0" "ramp-shear 0 0.1 steps=10 log" out-of-range "positive"
bad "ramp-shear beyond the rate limit" "ramp-shear 0.1 20 steps=10" out-of-range
bad "subscribe without a rate" "subscribe stress" bad-argument
bad "subscribe to no stream" "subscribe nope every=1" bad-argument "no stream 'nope'"
bad "subscribe every=0" "subscribe stress every=0" out-of-range
bad "subscribe with both keys" "subscribe stress every=1 dstrain=1" bad-argument
bad "unsubscribe nope" "unsubscribe nope" bad-argument
bad "unknown command" "frobnicate 1 2 3" unknown-command "unknown command 'frobnicate'"
bad "names are case-sensitive" "STATUS" unknown-command
bad "status with an argument" "status now" bad-argument "usage: status"
bad "status with a key" "status x=1" bad-argument "unknown key 'x'"
bad "a line that starts with key=value" "=5" bad-argument
bad "a malformed pair" "run steps==5" bad-argument
bad "an upper-case key" "run Steps=5" bad-argument
bad "get-param nope" "get-param nope" bad-argument "unknown parameter"
bad "help nope" "help nope" bad-argument
bad "pause without a programme" "pause" bad-state
bad "resume without a programme" "resume" bad-state
bad "too many words" "get-param $(printf 'dt %.0s' $(seq 1 40))" bad-argument "too many words"
badraw "NUL bytes in a line" 'sta\x00tus\n' not-ascii
badraw "binary junk" '\x01\x02\xff\xfe\x80\n' not-ascii
badraw "a CR inside a line" 'sta\rtus\n' not-ascii
badraw "DEL" 'status\x7f\n' not-ascii
badraw "UTF-8" 'set-phi 0.8\xc2\xa0\n' not-ascii

# a 100 KB line: one err line-too-long, the rest of the line is dropped, the next works
head -c 100000 /dev/zero | tr '\0' 'x' >"$DL_TMP/long"
echo >>"$DL_TMP/long"
cat "$DL_TMP/long" >&"${DL_W[a]}"
dl_send a "status"
dl_reply a
dl_check "100 KB line: err line-too-long" dl_prefix "$DL_REPLY" "err line-too-long "
dl_reply a
dl_check "100 KB line: one error only, then the next command's reply" dl_prefix "$DL_REPLY" "ok state=ready "
dl_check "100 KB line: sample unchanged" unchanged
# a line of exactly 4096 bytes is still a line; 4097 is not
printf 'help %s\n' "$(head -c 4091 /dev/zero | tr '\0' 'y')" >&"${DL_W[a]}"
dl_reply a
dl_check "a 4096-byte line is parsed (err bad-argument, not line-too-long)" dl_prefix "$DL_REPLY" "err bad-argument "
printf 'help %s\n' "$(head -c 4092 /dev/zero | tr '\0' 'y')" >&"${DL_W[a]}"
dl_reply a
dl_check "a 4097-byte line: err line-too-long" dl_prefix "$DL_REPLY" "err line-too-long "
# a long line in pieces with NUL bytes inside
for i in $(seq 1 20); do head -c 1000 /dev/zero >&"${DL_W[a]}"; done
dl_send a ""
dl_reply a
dl_check "20 KB of NUL bytes: err line-too-long" dl_prefix "$DL_REPLY" "err line-too-long "
dl_check "NUL flood: sample unchanged" unchanged

# framing: a line split across writes, CRLF, blank lines, several lines in one write
dl_send_raw a 'sta'
sleep 0.2
dl_send_raw a 'tus\n'
dl_reply a
dl_check "a line split across two writes" dl_prefix "$DL_REPLY" "ok state=ready "
dl_send_raw a 'status\r\n'
dl_reply a
dl_check "CRLF line ending" dl_prefix "$DL_REPLY" "ok state=ready "
dl_send_raw a '\n   \n\t\n\nget-param dt\n'
dl_reply a
dl_check "blank lines get no reply" test "$DL_REPLY" = "ok dt=0.01 step=100"
dl_send_raw a 'get-param n\nget-param dt\nget-param mu\n'
dl_reply a
r1=$DL_REPLY
dl_reply a
r2=$DL_REPLY
dl_reply a
dl_check "three commands in one write: three replies in order" \
    test "$r1|$r2|$DL_REPLY" = "ok n=300 step=100|ok dt=0.01 step=100|ok mu=1 step=100"

# random junk: every line gets an error, the daemon stays
head -c 200000 /dev/urandom | tr -d 'q' >"$DL_TMP/junk" # no accidental quit
cat "$DL_TMP/junk" >&"${DL_W[a]}"
echo >&"${DL_W[a]}"
dl_send a "get-param seed"
found=0
nerr=0
for i in $(seq 1 20000); do
    dl_recv a 20 || break
    case "$DL_LINE" in
    "ok seed=1 step=100")
        found=1
        break
        ;;
    err*) nerr=$((nerr + 1)) ;;
    esac
done
dl_check "200 KB of random bytes: answered with errors ($nerr), then the next command" test $found = 1
dl_check "random junk: sample unchanged" unchanged

# bytes after the last LF at the end of input are not a line (docs/protocol-syntax.md)
out=$(printf 'get-param dt\nshutdown' | timeout 20 socat -t 20 - "UNIX-CONNECT:$DL_SOCK")
dl_check "a last line without LF is not executed" test "$out" = "ok dt=0.01 step=100"
dl_check "and the log says so" grep -q "8 bytes after the last LF ignored" "$DL_TMP/daemon.log"

# a failed prepare leaves an empty sample that still answers
dl_cmd a "set-n 2"
dl_cmd a "prepare"
dl_check "prepare of 2 disks: err out-of-range (box too small)" dl_prefix "$DL_REPLY" "err out-of-range "
dl_cmd a "status"
dl_check "after the failed prepare: state=empty n=2" test "$(kv state)/$(kv n)" = "empty/2"
dl_cmd a "set-n 300"
dl_cmd a "prepare"
dl_check "and a good prepare works again" dl_prefix "$DL_REPLY" "ok n=300 "

dl_stop
dl_finish
