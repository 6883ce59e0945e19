# The protocol scripts' shared option parser (parse_options in client/protocols/common.sh),
# without a daemon: each kind of table entry sets what it says, the shared options go to
# common_option, an unknown option or a missing value dies with a message naming it, and
# is_number (need_number's and need_real's one syntax) takes what the daemon takes.
# $1 (the build's bin/) is not used.
set -uo pipefail
HERE=$(cd "$(dirname "$0")" && pwd) || exit 1
COMMON=$HERE/../client/protocols/common.sh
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

# parse ARGS...: parse_options in a subshell with a table of every kind; prints the
# variables it set (or the message it died with, and its status)
parse() {
    (
        # shellcheck source=../client/protocols/common.sh
        . "$COMMON"
        PHI=0.79 N=1000 PREPARE=1 OUT='' RATE=1 SAMPLING=every=10 MODE=log
        PARAMS=() MOTOR=()
        OPTIONS=("${SAMPLE_OPTIONS[@]}" "--rate RATE" "--tau MOTOR+tau=" "--dstrain SAMPLING:dstrain="
            "--lin MODE=lin")
        parse_options "$@"
        echo "PHI=$PHI N=$N PREPARE=$PREPARE OUT=$OUT RATE=$RATE SAMPLING=$SAMPLING MODE=$MODE"
        echo "PARAMS=${PARAMS[*]} MOTOR=${MOTOR[*]} CONN=${CONN[*]}"
    ) 2>&1
    echo "rc=$?"
}

out=$(parse)
check "defaults stay when no option is given" grep -qx \
    "PHI=0.79 N=1000 PREPARE=1 OUT= RATE=1 SAMPLING=every=10 MODE=log" <<<"$out"
out=$(parse --phi 0.8 --n 50 --no-prepare --out d --rate -2 --lin)
check "values and switches are set" grep -qx \
    "PHI=0.8 N=50 PREPARE=0 OUT=d RATE=-2 SAMPLING=every=10 MODE=lin" <<<"$out"
out=$(parse --param dt=1e-3 --tau 2 --param mu=1 --tau 3 --dstrain 0.5 --socket /s)
check "arrays collect every value, with the entry's prefix; the shared --socket" grep -qx \
    "PARAMS=dt=1e-3 mu=1 MOTOR=tau=2 tau=3 CONN=--socket /s" <<<"$out"
check "the colon entry sets PREFIX VALUE" grep -q "SAMPLING=dstrain=0.5 " <<<"$out"
out=$(parse --tcp=h:1 --rate "a b")
check "--tcp=H:P and a value with a blank" grep -qx "PARAMS= MOTOR= CONN=--tcp h:1" <<<"$out"
check "... the value kept whole" grep -q "RATE=a b " <<<"$out"
out=$(parse --frobnicate 1)
check "an unknown option: its message" grep -q -- ": unknown option --frobnicate (--help for usage)$" <<<"$out"
check "... and exit 1" grep -qx "rc=1" <<<"$out"
out=$(parse --phi 0.8 --rate)
check "a missing value: its message, exit 1" grep -q -- "--rate needs a value" <<<"$out"
check "... and exit 1" grep -qx "rc=1" <<<"$out"
out=$(parse --socket)
check "--socket without its path dies" grep -q -- "--socket needs a value" <<<"$out"

# with_common CMD...: CMD with common.sh's functions, in a subshell
with_common() {
    (
        # shellcheck source=../client/protocols/common.sh
        . "$COMMON"
        "$@"
    )
}
not_number() { ! with_common is_number "$1"; }
for v in 1 -2 +3.5 .5 5. 1e-3 2E+4; do check "is_number $v" with_common is_number "$v"; done
for v in "" x 1x 0.79x inf nan 0x10 " 1" "1 " 1e . - "1
2"; do check "not is_number '$v'" not_number "$v"; done
out=$(with_common need_number --n 0 int 2>&1)
check "need_number's message" grep -q -- "--n must be a whole number >= 1 (got '0')" <<<"$out"
out=$(with_common need_positive --time -1 2>&1)
check "need_positive's message" grep -q -- "--time must be positive, not -1" <<<"$out"
out=$(with_common need_real --x 1e 2>&1)
check "need_real's message" grep -q -- "--x must be a number, not '1e'" <<<"$out"

echo "test_protocol_options: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
