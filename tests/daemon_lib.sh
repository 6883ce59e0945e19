# Shared helpers of the daemon's integration tests (tests/test_daemon_*.sh).
#
#   source "$(dirname "$0")/daemon_lib.sh"
#   dl_init test_daemon_x "$1"        # $1: the build's bin/ directory
#   dl_start [rheod options...]       # a daemon on a socket in a fresh mktemp directory
#   dl_open c1                        # a persistent connection (socat through two FIFOs)
#   dl_cmd c1 "status"                # send one line, read its reply into DL_REPLY
#   dl_check "what" test "$x" = 1     # one check: prints ok/FAIL, counts
#   dl_stop                           # shutdown, exit status 0, socket removed, no
#   dl_finish                         #   sanitizer report; then the summary line
#
# Everything is bounded: every read has a timeout, every wait a deadline, and the EXIT trap
# kills whatever is left (daemon, socat processes) and removes the directory.

DL_PASS=0
DL_FAIL=0
DL_PID=
DL_TMP=
DL_REPLY=
DL_ROWS=()
DL_ASYNC=()
declare -A DL_W DL_R DL_P

# Sanitizer builds: report everything and exit non-zero (the caller's options win), but
# always with a small quarantine so that the RSS checks measure the daemon, not ASan's
# 256 MiB of freed blocks.  Harmless for a plain build.
export ASAN_OPTIONS="detect_leaks=1:malloc_context_size=10${ASAN_OPTIONS:+:$ASAN_OPTIONS}:quarantine_size_mb=16"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LC_ALL=C

dl_init() {
    DL_NAME=$1
    DL_BIN=$(cd "$2" 2>/dev/null && pwd)
    if [ -z "$DL_BIN" ] || [ ! -x "$DL_BIN/rheod" ]; then
        echo "usage: $0 BUILD/bin (no rheod in '$2')" >&2
        echo "$DL_NAME: 0 passed, 1 failed"
        exit 1
    fi
    for tool in socat timeout; do
        if ! command -v $tool >/dev/null; then
            echo "missing tool: $tool" >&2
            echo "$DL_NAME: 0 passed, 1 failed"
            exit 1
        fi
    done
    DL_TMP=$(mktemp -d /tmp/rheod-test.XXXXXX)
    DL_SOCK=$DL_TMP/rheod.sock
    trap dl_cleanup EXIT
}

dl_cleanup() {
    local n
    for n in "${!DL_W[@]}"; do dl_close "$n" 2>/dev/null; done
    if [ -n "$DL_PID" ] && kill -0 "$DL_PID" 2>/dev/null; then
        kill -KILL "$DL_PID" 2>/dev/null
        wait "$DL_PID" 2>/dev/null
    fi
    for n in $(jobs -p); do kill -KILL "$n" 2>/dev/null; done
    if [ -n "${DL_KEEP:-}" ]; then
        echo "# kept $DL_TMP"
    elif [ -n "$DL_TMP" ]; then
        rm -rf "$DL_TMP"
    fi
}

# dl_check DESCRIPTION COMMAND...: the check passes when COMMAND succeeds.
# A leading "!" negates.  A failure also shows the last reply read.
dl_check() {
    local what=$1 neg=0 rc
    shift
    if [ "$1" = "!" ]; then
        neg=1
        shift
    fi
    "$@"
    rc=$?
    if [ $neg = 1 ]; then rc=$((!rc)); fi
    if [ $rc = 0 ]; then
        DL_PASS=$((DL_PASS + 1))
        echo "ok   $what"
    else
        DL_FAIL=$((DL_FAIL + 1))
        echo "FAIL $what"
        echo "#    last reply: ${DL_REPLY:0:300}"
    fi
}

# dl_note TEXT: informational output, not a check.
dl_note() {
    echo "#    $*"
}

dl_finish() {
    echo "$DL_NAME: $DL_PASS passed, $DL_FAIL failed"
    [ "$DL_FAIL" -eq 0 ]
    exit $?
}

# Whether the string $1 starts with $2.
dl_prefix() {
    case "$1" in "$2"*) return 0 ;; esac
    return 1
}

# Whether the string $1 contains $2.
dl_has() {
    case "$1" in *"$2"*) return 0 ;; esac
    return 1
}

# dl_kv LINE KEY: prints the value of KEY in a reply line (nothing when absent).
dl_kv() {
    local w
    for w in $1; do
        case "$w" in "$2="*)
            printf '%s' "${w#"$2"=}"
            return 0
            ;;
        esac
    done
    return 1
}

# dl_keys LINE: prints the keys of a reply line, space separated, in order.
dl_keys() {
    local w out=
    for w in $1; do
        case "$w" in *=*) out="$out ${w%%=*}" ;; esac
    done
    printf '%s' "${out# }"
}

# ---- the daemon ----

# dl_start [OPTIONS...]: starts rheod on $DL_SOCK (log $DL_TMP/daemon.log, stderr
# $DL_TMP/daemon.err) and waits until it answers.  Returns non-zero if it does not.
dl_start() {
    rm -f "$DL_TMP/daemon.err"
    "$DL_BIN/rheod" --socket "$DL_SOCK" --data-dir "$DL_TMP/data" --log "$DL_TMP/daemon.log" \
        "$@" 2>>"$DL_TMP/daemon.err" &
    DL_PID=$!
    local i
    for i in $(seq 1 200); do
        if [ -S "$DL_SOCK" ] && dl_oneshot status 2>/dev/null | grep -q '^ok state='; then
            return 0
        fi
        kill -0 "$DL_PID" 2>/dev/null || break
        sleep 0.05
    done
    echo "# the daemon did not come up; stderr:" >&2
    cat "$DL_TMP/daemon.err" >&2
    return 1
}

# dl_wait_exit SECONDS: waits for the daemon to exit; sets DL_EXIT (124 when it did not).
dl_wait_exit() {
    local i limit=$(($1 * 20))
    DL_EXIT=124
    for i in $(seq 1 $limit); do
        if ! kill -0 "$DL_PID" 2>/dev/null; then
            wait "$DL_PID"
            DL_EXIT=$?
            DL_PID=
            return 0
        fi
        sleep 0.05
    done
    return 1
}

# Whether the daemon's stderr holds a sanitizer report.
dl_sanitizer_clean() {
    ! grep -qE 'AddressSanitizer|LeakSanitizer|ThreadSanitizer|runtime error:|UndefinedBehaviorSanitizer' \
        "$DL_TMP/daemon.err" 2>/dev/null
}

# dl_stop: `shutdown`, then the checks every test ends a daemon with.
dl_stop() {
    local n
    for n in "${!DL_W[@]}"; do dl_close "$n"; done
    dl_oneshot shutdown >/dev/null 2>&1
    dl_wait_exit 30
    dl_check "daemon exits with status 0 after shutdown (got $DL_EXIT)" test "$DL_EXIT" = 0
    dl_check "socket file removed at exit" test ! -e "$DL_SOCK"
    dl_check "no sanitizer report on the daemon's stderr" dl_sanitizer_clean
    if ! dl_sanitizer_clean; then head -60 "$DL_TMP/daemon.err"; fi
}

# dl_rss_allowance KIB: prints KIB, or 4 x KIB for a sanitizer build (shadow memory,
# redzones and the quarantine inflate the resident set).
dl_rss_allowance() {
    if ldd "$DL_BIN/rheod" 2>/dev/null | grep -qE 'lib(asan|tsan)'; then
        echo $(($1 * 4))
    else
        echo "$1"
    fi
}

# dl_rss: the daemon's resident set in KiB.
dl_rss() {
    awk '/^VmRSS:/ {print $2}' "/proc/$DL_PID/status" 2>/dev/null
}

# ---- connections ----

# dl_oneshot LINE...: one connection that sends the lines, half-closes, and prints all the
# daemon says until it closes the connection (it does after the last reply).
dl_oneshot() {
    printf '%s\n' "$@" | timeout 60 socat -t 60 - "UNIX-CONNECT:$DL_SOCK"
}

# dl_open NAME [nc]: a persistent connection through socat (or `nc -N -U` with "nc"); the
# client reads from NAME.in and writes to NAME.out.
dl_open() {
    local n=$1 w r
    local -a client=(socat -t 1 "UNIX-CONNECT:$DL_SOCK" -)
    [ "$2" = nc ] && client=(nc -N -U "$DL_SOCK")
    rm -f "$DL_TMP/$n.in" "$DL_TMP/$n.out"
    mkfifo "$DL_TMP/$n.in" "$DL_TMP/$n.out"
    # the child must not keep other connections' FIFO ends open (their EOF would wait)
    (
        for fd in "${DL_W[@]}" "${DL_R[@]}"; do eval "exec $fd>&-"; done
        exec "${client[@]}" <"$DL_TMP/$n.in" >"$DL_TMP/$n.out" 2>>"$DL_TMP/socat.err"
    ) &
    DL_P[$n]=$!
    exec {w}>"$DL_TMP/$n.in"
    exec {r}<"$DL_TMP/$n.out"
    DL_W[$n]=$w
    DL_R[$n]=$r
}

# dl_close NAME: closes our ends (the daemon sees EOF) and waits for socat (bounded).
dl_close() {
    local n=$1 i
    local w=${DL_W[$n]} r=${DL_R[$n]}
    [ -n "$w" ] || return 0
    exec {w}>&-
    for i in $(seq 1 100); do
        kill -0 "${DL_P[$n]}" 2>/dev/null || break
        sleep 0.05
    done
    kill -KILL "${DL_P[$n]}" 2>/dev/null
    wait "${DL_P[$n]}" 2>/dev/null
    exec {r}<&-
    unset "DL_W[$n]" "DL_R[$n]" "DL_P[$n]"
}

# dl_send NAME LINE: sends LINE and a newline.
dl_send() {
    printf '%s\n' "$2" >&"${DL_W[$1]}"
}

# dl_send_raw NAME FORMAT: sends printf FORMAT as is (escapes like \x00 allowed).
dl_send_raw() {
    # shellcheck disable=SC2059 # the bytes are given as a printf format on purpose
    printf "$2" >&"${DL_W[$1]}"
}

# dl_recv NAME [SECONDS]: reads one line into DL_LINE; non-zero on timeout or EOF.
dl_recv() {
    DL_LINE=
    IFS= read -r -t "${2:-20}" -u "${DL_R[$1]}" DL_LINE
}

# dl_reply NAME [SECONDS]: reads up to the next reply (ok/err) into DL_REPLY; `data` and
# `event` lines before it go to DL_ASYNC; a reply announcing rows=K or lines=K has its K
# lines read into DL_ROWS.  Non-zero (DL_REPLY empty) on timeout.
dl_reply() {
    DL_REPLY=
    DL_ROWS=()
    DL_ASYNC=()
    local k i
    while dl_recv "$1" "${2:-20}"; do
        case "$DL_LINE" in
        ok* | err*)
            DL_REPLY=$DL_LINE
            k=$(dl_kv "$DL_LINE" rows || dl_kv "$DL_LINE" lines)
            if [ -n "$k" ] && dl_prefix "$DL_LINE" "ok"; then
                for ((i = 0; i < k; i++)); do
                    dl_recv "$1" "${2:-20}" || return 1
                    DL_ROWS+=("$DL_LINE")
                done
            fi
            return 0
            ;;
        *) DL_ASYNC+=("$DL_LINE") ;;
        esac
    done
    return 1
}

# dl_cmd NAME LINE [SECONDS]: dl_send then dl_reply.
dl_cmd() {
    dl_send "$1" "$2"
    dl_reply "$1" "${3:-20}"
}

# dl_async_has PREFIX: whether one of DL_ASYNC starts with PREFIX.
dl_async_has() {
    local l
    for l in "${DL_ASYNC[@]}"; do dl_prefix "$l" "$1" && return 0; done
    return 1
}
