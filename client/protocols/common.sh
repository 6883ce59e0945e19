# Shared helpers of the protocol scripts: sourced, not run.
#
#   connect           finds rheoctl, checks that rheod answers (dies if not)
#   ctl ARGS...       rheoctl with the connection options; dies on any failure
#   ctl_try ARGS...   the same, but returns rheoctl's status (1: err reply) instead
#   get KEY CMD...    one value of CMD's reply (ctl CMD --get KEY)
#   setup_sample      set-n / set-phi / set-param / prepare from $N $PHI $PARAMS
#   run_wait ARGS...  run ARGS (strain=S, steps=K, ...), then wait until it is over
#   kv KEY LINE       the value of KEY in a reply line
#   rates_down LIST   the numbers of LIST one per line, highest first (rates_up: lowest)
#   png_terminal W H  the gnuplot `set terminal` line for a W x H PNG
#   plot FILE.gp      runs gnuplot on FILE.gp if gnuplot is there, else says how to
#   die MSG / say MSG messages on stderr; usage: the script's header, exit 0
#
# The scripts parse their own options; common_option handles the ones they share:
#   --socket PATH | --tcp HOST:PORT    where rheod is (default: $RHEOD_SOCKET)
#   --rheoctl PATH                     which rheoctl (default: $RHEOCTL, PATH, the build)
# rheoctl is looked up as: --rheoctl, $RHEOCTL, `rheoctl` on PATH, then build/bin/rheoctl
# of the source tree this script lives in.

# The script's header comment (from line 2 to `set -euo pipefail`), then exit 0.
usage() {
    sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'
    exit 0
}

# Numbers are written and read with a decimal point, whatever the user's locale.
export LC_ALL=C

say() { printf '%s: %s\n' "${0##*/}" "$*" >&2; }
die() {
    say "$*"
    exit 1
}

CONN=()
RHEOCTL=${RHEOCTL:-}

# common_option "$@": when $1 is a shared option, takes it and sets SHIFT to the number of
# words used (1 or 2); else SHIFT=0.
common_option() {
    SHIFT=0
    case $1 in
    --socket | --tcp)
        [ $# -ge 2 ] || die "$1 needs a value"
        CONN=("$1" "$2")
        SHIFT=2
        ;;
    --socket=* | --tcp=*)
        CONN=("${1%%=*}" "${1#*=}")
        SHIFT=1
        ;;
    --rheoctl)
        [ $# -ge 2 ] || die "$1 needs a value"
        RHEOCTL=$2
        SHIFT=2
        ;;
    esac
}

find_rheoctl() {
    if [ -n "$RHEOCTL" ]; then
        [ -x "$RHEOCTL" ] || die "rheoctl not found at $RHEOCTL"
        return
    fi
    if command -v rheoctl > /dev/null 2>&1; then
        RHEOCTL=$(command -v rheoctl)
        return
    fi
    local here
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
    for cand in "$here/../../build/bin/rheoctl" "$here/../../build-client/bin/rheoctl"; do
        if [ -x "$cand" ]; then
            RHEOCTL=$cand
            return
        fi
    done
    die "cannot find rheoctl: build it, put it on PATH or set RHEOCTL"
}

ctl_try() {
    "$RHEOCTL" -q "${CONN[@]}" "$@"
}

ctl() {
    "$RHEOCTL" -q "${CONN[@]}" "$@" || die "failed: rheoctl $*"
}

get() {
    local key=$1
    shift
    ctl "$@" --get "$key"
}

# Checks that rheod answers before any work is done.
connect() {
    find_rheoctl
    "$RHEOCTL" -q "${CONN[@]}" --timeout 10 status > /dev/null ||
        die "no rheod to talk to (give --socket PATH or set RHEOD_SOCKET)"
}

# N, PHI and PARAMS (an array of key=value) describe the sample; PREPARE=0 keeps the one
# the daemon has.
setup_sample() {
    [ "${PREPARE:-1}" = 1 ] || return 0
    ctl set-n "$N" > /dev/null
    [ ${#PARAMS[@]} -eq 0 ] || ctl set-param "${PARAMS[@]}" > /dev/null
    ctl set-phi "$PHI" > /dev/null
    ctl prepare > /dev/null
}

# Runs a programme (the rest of a `run` command, e.g. strain=2) and waits for its end;
# dies when it ended without finishing (stopped by someone else: `wait` says finished=0).
run_wait() {
    ctl run "$@" > /dev/null
    [ "$(ctl wait --get finished)" = 1 ] || die "run $* was stopped before it finished"
}

have_gnuplot() {
    command -v gnuplot > /dev/null 2>&1
}

# plot FILE.gp: the PNG it writes, or a note that it could not.
plot() {
    if have_gnuplot; then
        gnuplot "$1" || die "gnuplot failed on $1"
    else
        say "gnuplot not found: no PNG (apt-get install gnuplot-nox, then: gnuplot $1)"
    fi
}

# Terminal line for gnuplot: pngcairo when this gnuplot has it, else the plain png one.
png_terminal() {
    if have_gnuplot && gnuplot -e 'set terminal' 2>&1 | grep -q pngcairo; then
        echo "set terminal pngcairo size ${1:-1200},${2:-500} font 'sans,10'"
    else
        echo "set terminal png size ${1:-1200},${2:-500}"
    fi
}

# kv KEY "ok a=1 b=2 ...": the value of KEY in a reply line, or nothing.
kv() {
    printf '%s\n' "$2" | awk -v k="$1" '{
        for (i = 2; i <= NF; i++) {
            e = index($i, "=")
            if (e > 1 && substr($i, 1, e - 1) == k) { print substr($i, e + 1); exit }
        }
    }'
}

# The words of a list of numbers, one per line, highest first / lowest first.
rates_down() { printf '%s\n' $1 | sort -g -r; }
rates_up() { printf '%s\n' $1 | sort -g; }
