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
# Options: a script declares its own in the array OPTIONS (below: parse_options), sets their
# defaults as plain variables, and calls `parse_options "$@"`; common_option handles the
# ones every script shares:
#   --socket PATH | --tcp HOST:PORT    where rheod is (default: $RHEOD_SOCKET)
#   --token-file FILE                  TCP: the daemon's token (default: $RHEOD_TOKEN_FILE,
#                                      else the socket's PATH.token; rheoctl sends it)
#   --rheoctl PATH                     which rheoctl (default: $RHEOCTL, the installation's,
#                                      PATH, the build)
# rheoctl is looked up as: --rheoctl, $RHEOCTL, the installation's bin/rheoctl (when these
# scripts are installed: installed.sh beside this file names that bin/, docs/install.md),
# `rheoctl` on PATH, then build/bin/rheoctl of the source tree this script lives in.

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
    --token-file) # rheoctl reads it from the environment: every call of every script
        [ $# -ge 2 ] || die "$1 needs a value"
        export RHEOD_TOKEN_FILE=$2
        SHIFT=2
        ;;
    --token-file=*)
        export RHEOD_TOKEN_FILE=${1#*=}
        SHIFT=1
        ;;
    --rheoctl)
        [ $# -ge 2 ] || die "$1 needs a value"
        RHEOCTL=$2
        SHIFT=2
        ;;
    esac
}

# parse_options "$@": the command line, from the table OPTIONS that the script declares,
# one entry a word pair "FLAG TARGET":
#   --phi PHI             takes a value: PHI=VALUE
#   --param PARAMS+       takes a value, appended to the array PARAMS
#   --tau MOTOR+tau=      takes a value, appended to MOTOR as tau=VALUE
#   --dstrain SAMPLING:dstrain=
#                         takes a value: SAMPLING=dstrain=VALUE
#   --no-prepare PREPARE=0
#                         takes none: PREPARE=0
# SAMPLE_OPTIONS are the sample's (--phi --n --param --no-prepare --out), for a script to
# put in its table.  -h/--help prints the script's header (usage) and exits 0; the shared
# options go to common_option; anything else, or a FLAG without its value, dies with a
# message that names it.  Values are checked after parsing, with need_number (or need_real
# and its kin), where the script says what each must be.
SAMPLE_OPTIONS=("--phi PHI" "--n N" "--param PARAMS+" "--no-prepare PREPARE=0" "--out OUT")

parse_options() {
    local entry flag target var
    while [ $# -gt 0 ]; do
        common_option "$@"
        if [ "$SHIFT" -gt 0 ]; then
            shift "$SHIFT"
            continue
        fi
        case $1 in -h | --help) usage ;; esac
        target=
        for entry in "${OPTIONS[@]}"; do
            read -r flag target <<<"$entry"
            [ "$flag" = "$1" ] && break
            target=
        done
        [ -n "$target" ] || die "unknown option $1 (--help for usage)"
        case $target in
        *=* | *+* | *:*) var=${target%%[=+:]*} ;;
        *) var=$target ;;
        esac
        if [ "${target:${#var}:1}" = = ]; then # a switch: no value
            printf -v "$var" '%s' "${target#*=}"
            shift
            continue
        fi
        [ $# -ge 2 ] || die "$1 needs a value (--help for usage)"
        case ${target:${#var}:1} in
        +)
            local -n po_list=$var
            po_list+=("${target#*+}$2")
            unset -n po_list
            ;;
        :) printf -v "$var" '%s' "${target#*:}$2" ;;
        *) printf -v "$var" '%s' "$2" ;;
        esac
        shift 2
    done
}

find_rheoctl() {
    if [ -n "$RHEOCTL" ]; then
        [ -x "$RHEOCTL" ] || die "rheoctl not found at $RHEOCTL"
        return
    fi
    local here
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
    if [ -f "$here/installed.sh" ]; then
        . "$here/installed.sh"
        if [ -x "$RHEOD_INSTALLED_BINDIR/rheoctl" ]; then
            RHEOCTL=$RHEOD_INSTALLED_BINDIR/rheoctl
            return
        fi
    fi
    if command -v rheoctl > /dev/null 2>&1; then
        RHEOCTL=$(command -v rheoctl)
        return
    fi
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

# words LIST: the blank-separated words of LIST, one per line (no globbing: a word such as
# `*` stays itself).
words() {
    local w
    read -r -d '' -a w <<<"$1" || true # read ends at the end of input: status 1
    [ ${#w[@]} -eq 0 ] || printf '%s\n' "${w[@]}"
}

# The words of a list of numbers, one per line, highest first / lowest first.
rates_down() { words "$1" | sort -g -r; }
rates_up() { words "$1" | sort -g; }

# ---- oscillatory tests (amplitude-sweep.sh, frequency-sweep.sh, thixotropy-3itt.sh) ----
#   need_number NAME VALUE [pos|nonneg|int|count]   dies unless VALUE is such a number
#   log_points FROM TO PER_DECADE    a log-spaced list from FROM to TO (both ends included)
#   sample_dt                        the time step the sample will run at (--param dt= or
#                                    the daemon's)
#   check_osc AMP FREQ               dies unless the daemon can run this oscillation at dt
#   osc_point AMP FREQ CYCLES SKIP   oscillate, wait, print get-moduli's reply
#   moduli_row LINE                  amp freq G' G'_err G'' G''_err tan_d tan_d_err
#                                    |eta*| |eta*|_err |G*| sigma0 i3 i5 analysed (TSV)
#   osc_sweep TSV LOG CYCLES SKIP SAY AMP:FREQ ...
#                                    osc_point at each pair, moduli_row each into TSV
#   plot_png FILE.gp FILE.png        gnuplot, never leaving an old or a half-written PNG
#   has_positive_moduli FILE         whether some row has G' > 0 and G'' > 0
#   crossings FILE XCOL Y1 E1 Y2 E2  where Y1 - Y2 changes sign along FILE's rows: the
#                                    log-interpolated x, its error and the y there

# is_number V: whether V is a decimal number as the daemon reads one (sign, digits, a point,
# an exponent; no inf, nan, hex or blanks).  need_number and need_real (below) both check
# with it; their messages differ because the tests and docs quote each family's own.
is_number() {
    [[ $1 =~ ^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$ ]]
}

# need_number NAME VALUE [pos|nonneg|int|count]: a finite number (pos: > 0; nonneg: >= 0;
# int: a whole number >= 1; count: >= 0), else a message naming the option and exit 1.
need_number() {
    local name=$1 v=$2 kind=${3:-pos}
    { is_number "$v" && printf '%s\n' "$v" | awk -v k="$kind" '
        { x = $1 + 0
          if (k == "pos" && !(x > 0)) exit 1
          if (k == "nonneg" && !(x >= 0)) exit 1
          if (k == "int" && !(x >= 1 && x == int(x))) exit 1
          if (k == "count" && !(x >= 0 && x == int(x))) exit 1 }'; } ||
        case $kind in
        pos) die "$name must be a positive number (got '$v')" ;;
        nonneg) die "$name must be a number >= 0 (got '$v')" ;;
        count) die "$name must be a whole number >= 0 (got '$v')" ;;
        *) die "$name must be a whole number >= 1 (got '$v')" ;;
        esac
}

# log_points FROM TO PER_DECADE: FROM, then PER_DECADE points per decade towards TO (up or
# down), TO last; one per line (a single point when FROM = TO).
log_points() {
    awk -v a="$1" -v b="$2" -v k="$3" 'BEGIN {
        if (a == b) { printf "%.6g\n", a; exit }
        n = int(k * (log(b / a) < 0 ? -1 : 1) * log(b / a) / log(10) + 0.5)
        if (n < 1) n = 1
        for (i = 0; i <= n; i++) printf "%.6g\n", a * exp(log(b / a) * i / n)
    }'
}

# The time step the sample will run at: a dt= in PARAMS wins over the daemon's setting.
sample_dt() {
    local p dt=
    for p in "${PARAMS[@]}"; do
        case $p in dt=*) dt=${p#dt=} ;; esac
    done
    [ -n "$dt" ] || dt=$(get dt get-param)
    echo "$dt"
}

# check_osc AMP FREQ: the daemon's own limits on an oscillation, said before any work is
# done: a cycle of at least 16 steps at dt (so freq <= 2 pi/(16 dt), well inside the
# Nyquist frequency pi/dt of the sampled stress), and a rate amplitude AMP*FREQ <= 10.
check_osc() {
    local dt why
    dt=$(sample_dt)
    why=$(awk -v a="$1" -v w="$2" -v dt="$dt" 'BEGIN {
        lim = 2 * 3.141592653589793 / (16 * dt)
        if (w > lim * (1 + 1e-9)) {
            printf "freq=%s is beyond the limit of the time step dt=%s: a cycle needs at least 16 steps, so freq <= 2pi/(16 dt) = %.6g (the Nyquist frequency of the sampled stress is pi/dt = %.6g)\n", w, dt, lim, 3.141592653589793 / dt
            exit 1
        }
        if (a * w > 10) { printf "amplitude*freq = %g: the rate amplitude gamma0 omega must not exceed 10\n", a * w; exit 1 }
    }') || die "amplitude=$1 freq=$2: $why"
}

# osc_point AMP FREQ CYCLES SKIP: one oscillation on the sample as it is; prints the
# get-moduli reply.  Dies when the oscillation did not finish.  A note on stderr when a
# cycle has fewer than 320 steps: the analysis then shows a viscous stress with an apparent
# G' = G'' tan(pi/M) above 1% (tests/test_osc_phase.c).
osc_point() {
    local m
    m=$(ctl oscillate amplitude="$1" freq="$2" cycles="$3" skip="$4" --get period_steps)
    [ "$m" -ge 320 ] ||
        say "note: freq=$2 gives $m steps per cycle: a viscous stress shows G' = $(awk -v m="$m" 'BEGIN { printf "%.3g", sin(3.141592653589793 / m) / cos(3.141592653589793 / m) }') G'' (a smaller dt helps)"
    [ "$(ctl wait --get finished)" = 1 ] || die "oscillate amplitude=$1 freq=$2 was stopped"
    ctl get-moduli
}

# moduli_row LINE: a get-moduli reply as one TSV row (columns: see above).  Errors: G' and
# G'' carry get-moduli's errors (the scatter of the analysed cycles over sqrt(cycles));
# tan delta, |eta*| and |G*| take them as independent; sigma0 = gamma0 |G*| is the stress
# amplitude of the first harmonic.  A quantity that cannot be computed is nan.
moduli_row() {
    printf '%s\n' "$1" | awk -v OFS='\t' -v OFMT=%.10g '
        function num(k) { return (k in v) && v[k] != "nan" && v[k] != "-nan" ? v[k] + 0 : "nan" }
        {
            for (i = 2; i <= NF; i++) {
                e = index($i, "=")
                if (e > 1) v[substr($i, 1, e - 1)] = substr($i, e + 1)
            }
            a = num("amplitude"); w = num("freq"); gp = num("gp"); gpp = num("gpp")
            ep = num("gp_err"); epp = num("gpp_err")
            gs = sqrt(gp * gp + gpp * gpp)
            if (ep == "nan" || epp == "nan") { td_e = "nan"; gs_e = "nan"; es_e = "nan" }
            else {
                gs_e = gs > 0 ? sqrt((gp * ep) ^ 2 + (gpp * epp) ^ 2) / gs : "nan"
                es_e = gs_e == "nan" ? "nan" : gs_e / w
                td_e = (gp != 0 && gpp != 0) ? sqrt((ep / gp) ^ 2 + (epp / gpp) ^ 2) * (gpp / gp < 0 ? -gpp / gp : gpp / gp) : "nan"
            }
            td = gp != 0 ? gpp / gp : "nan"
            print a, w, gp, ep, gpp, epp, td, td_e, gs / w, es_e, gs, a * gs, num("i3"), num("i5"), num("analysed")
        }'
}

# osc_sweep TSV LOG CYCLES SKIP SAY AMP:FREQ ...: an oscillation (osc_point) at each
# (amplitude, frequency) in turn; the replies go to LOG, a moduli_row each to TSV (written
# as TSV.tmp, moved to TSV once every point is in), and after each point the awk program
# SAY, given that row, writes the line said about it.
osc_sweep() {
    local tsv=$1 log=$2 cycles=$3 skip=$4 prog=$5 pt reply
    shift 5
    printf '%b\n' "$MODULI_HEADER" > "$tsv.tmp"
    : > "$log"
    for pt in "$@"; do
        reply=$(osc_point "${pt%%:*}" "${pt#*:}" "$cycles" "$skip")
        printf '%s\n' "$reply" >> "$log"
        moduli_row "$reply" >> "$tsv.tmp"
        say "$(tail -n 1 "$tsv.tmp" | awk "$prog")"
    done
    mv "$tsv.tmp" "$tsv"
}
MODULI_HEADER='gamma0\tomega\tGp\tGp_err\tGpp\tGpp_err\ttan_delta\ttan_delta_err\teta_star\teta_star_err\tG_star\tsigma0\tI3_I1\tI5_I1\tcycles'

# plot_png FILE.gp FILE.png: plot, but never leave an old or a half-written PNG: the PNG is
# removed first, and again when gnuplot fails.
plot_png() {
    rm -f "$2"
    if have_gnuplot; then
        gnuplot "$1" || {
            rm -f "$2"
            die "gnuplot failed on $1"
        }
    else
        say "gnuplot not found: no PNG (apt-get install gnuplot-nox, then: gnuplot $1)"
    fi
}

# has_positive_moduli FILE: whether a row of a moduli table has G' > 0 and G'' > 0 (a log
# plot of a sample that carries no stress would have nothing to show).
has_positive_moduli() {
    awk -F'\t' 'NR > 1 && $3 ~ /^[+]?[0-9.]/ && $3 + 0 > 0 && $5 ~ /^[+]?[0-9.]/ && $5 + 0 > 0 { ok = 1 }
        END { exit !ok }' "$1"
}

# crossings FILE XCOL Y1 E1 Y2 E2: the rows of FILE (TSV, a header line) in order; where
# d = Y1 - Y2 changes sign between two rows, prints "x x_err y" with x interpolated
# linearly in log x and log y, its error from the two rows' errors E1, E2 (columns; the
# grid spacing is a further limit, not included) and y the interpolated Y1 there.
crossings() {
    awk -F'\t' -v xc="$2" -v c1="$3" -v e1="$4" -v c2="$5" -v e2="$6" '
        function err(s) { return s ~ /^[-+]?[0-9.]/ ? s + 0 : 0 }
        NR == 1 { next }
        function pos(s) { return s ~ /^[+]?[0-9.]/ && s + 0 > 0 }
        !(pos($xc) && pos($c1) && pos($c2)) { have = 0; next }
        {
            x = log($xc); d = log($c1) - log($c2)
            s = sqrt((err($e1) / $c1) ^ 2 + (err($e2) / $c2) ^ 2)
            y = log($c1)
            if (have && (d > 0) != (pd > 0) && d != pd) {
                t = pd / (pd - d)
                st = sqrt((d * ps) ^ 2 + (pd * s) ^ 2) / (pd - d) ^ 2
                lx = px + t * (x - px)
                printf "%.6g\t%.3g\t%.6g\n", exp(lx), exp(lx) * st * (x > px ? x - px : px - x), exp(py + t * (y - py))
            }
            px = x; pd = d; ps = s; py = y; have = 1
        }' "$1"
}

# ---- the rheometer's test library (creep-recovery, step-strain, yield-stress, start-up) ----
#
#   SAMPLE_OPTIONS           the table entries of --phi --n --param --no-prepare --out
#                            (sets PHI N PARAMS PREPARE OUT; see parse_options)
#   need_real NAME V         dies unless V is a finite number   (need_positive: > 0,
#                            need_nonneg: >= 0, need_nonzero: != 0, need_count: integer >= 1)
#   follow_prog STREAM K OUT CMD...
#                            records STREAM every K steps into OUT (TSV) while the programme
#                            CMD runs; dies unless it finished
#   fit_line FILE X Y XLO XHI [BLOCKS]
#                            least squares Y = a + b X over the rows with XLO <= X <= XHI:
#                            prints "a a_err b b_err n"; the errors are the scatter of the
#                            fits of BLOCKS (default 4) consecutive blocks / sqrt(BLOCKS)
#                            (the residuals of a time series are correlated: the plain
#                            least-squares errors would be far too small), or nan with
#                            fewer than 2 rows a block
#   block_mean FILE Y X XLO XHI [BLOCKS]
#                            mean of column Y over XLO <= X <= XHI: "mean err n", err from
#                            BLOCKS block means (default 8)
#   col_index FILE NAME      the column number of NAME in FILE's header (empty if none)
#   plot_to FILE.gp PNG      gnuplot FILE.gp (which sets output PNG) writing PNG.part, then
#                            PNG.part -> PNG: never an old PNG beside new tables, never a
#                            half-written one
# Columns are given by their header names.

need_real() {
    is_number "$2" || die "$1 must be a number, not '$2'"
}
need_positive() {
    need_real "$1" "$2"
    awk -v v="$2" 'BEGIN { exit !(v + 0 > 0) }' || die "$1 must be positive, not $2"
}
need_nonneg() {
    need_real "$1" "$2"
    awk -v v="$2" 'BEGIN { exit !(v + 0 >= 0) }' || die "$1 must not be negative ($2)"
}
need_nonzero() {
    need_real "$1" "$2"
    awk -v v="$2" 'BEGIN { exit !(v + 0 != 0) }' || die "$1 must not be zero"
}
need_count() {
    [[ $2 =~ ^[0-9]+$ && $2 -ge 1 ]] || die "$1 must be a whole number >= 1, not '$2'"
}

follow_prog() {
    local stream=$1 every=$2 out=$3 log=$3.events
    shift 3
    "$RHEOCTL" "${CONN[@]}" follow "$stream" every="$every" --then "$*" \
        --until-event finished,stopped,unstable > "$out.part" 2> "$log" ||
        die "$*: recording failed: $(tail -n 3 "$log")"
    grep -q '^event finished' "$log" ||
        die "$* did not finish: $(grep '^event' "$log" | tail -n 1)"
    mv "$out.part" "$out"
}

col_index() {
    head -n 1 "$1" | awk -F'\t' -v k="$2" '{ for (i = 1; i <= NF; i++) if ($i == k) { print i; exit } }'
}

fit_line() {
    local x y
    x=$(col_index "$1" "$2")
    y=$(col_index "$1" "$3")
    [[ -n $x && -n $y ]] || die "fit_line: no column $2 or $3 in $1"
    awk -F'\t' -v x="$x" -v y="$y" -v lo="$4" -v hi="$5" -v nb="${6:-4}" '
        function fit(i0, i1,    i, n, sx, sy, sxx, sxy, d) {
            n = i1 - i0; sx = sy = sxx = sxy = 0
            for (i = i0; i < i1; i++) { sx += X[i]; sy += Y[i]; sxx += X[i] * X[i]; sxy += X[i] * Y[i] }
            d = n * sxx - sx * sx
            if (n < 2 || d == 0) return 0
            B = (n * sxy - sx * sy) / d; A = (sy - B * sx) / n
            return 1
        }
        BEGIN { m = 0 }
        NR > 1 && $x + 0 >= lo + 0 && $x + 0 <= hi + 0 && $y != "nan" { X[m] = $x + 0; Y[m] = $y + 0; m++ }
        END {
            if (!fit(0, m)) { print "nan nan nan nan", m + 0; exit }
            a = A; b = B; k = 0; sa = sa2 = sb = sb2 = 0
            for (j = 0; j < nb; j++) {
                if (!fit(int(j * m / nb), int((j + 1) * m / nb))) continue
                k++; sa += A; sa2 += A * A; sb += B; sb2 += B * B
            }
            if (k < 2) { printf "%.10g nan %.10g nan %d\n", a, b, m; exit }
            va = (sa2 - sa * sa / k) / (k - 1); vb = (sb2 - sb * sb / k) / (k - 1)
            printf "%.10g %.10g %.10g %.10g %d\n", a, sqrt(va > 0 ? va / k : 0), b, sqrt(vb > 0 ? vb / k : 0), m
        }' "$1"
}

block_mean() {
    local x y
    y=$(col_index "$1" "$2")
    x=$(col_index "$1" "$3")
    [[ -n $x && -n $y ]] || die "block_mean: no column $2 or $3 in $1"
    awk -F'\t' -v x="$x" -v y="$y" -v lo="$4" -v hi="$5" -v nb="${6:-8}" '
        BEGIN { m = 0 }
        NR > 1 && $x + 0 >= lo + 0 && $x + 0 <= hi + 0 && $y != "nan" { Y[m++] = $y + 0 }
        END {
            if (m < 1) { print "nan nan 0"; exit }
            for (i = 0; i < m; i++) s += Y[i]
            mean = s / m
            if (m < 2 * nb) { printf "%.10g nan %d\n", mean, m; exit }
            for (j = 0; j < nb; j++) {
                t = 0; c = 0
                for (i = int(j * m / nb); i < int((j + 1) * m / nb); i++) { t += Y[i]; c++ }
                t /= c; q += (t - mean) * (t - mean)
            }
            printf "%.10g %.10g %d\n", mean, sqrt(q / (nb - 1) / nb), m
        }' "$1"
}

# RESULTS_AWK: awk functions for a results.tsv: num(x) (x is a number), g6(x) (6 digits),
# row(quantity, symbol, value, error, unit, note) prints one row; results_header().
RESULTS_AWK='
    function num(x) { return x != "nan" && x != "" && x == x + 0 }
    function g6(x) { return num(x) ? sprintf("%.6g", x) : x }
    function row(q, sym, v, e, u, note) { print q, sym, g6(v), g6(e), u, note }
    function results_header() { print "quantity", "symbol", "value", "error", "unit", "note" }
'

plot_to() {
    rm -f "$2" "$2.part"
    sed "s|^set output '$2'\$|set output '$2.part'|" "$1" > "$1.part"
    plot "$1.part"
    rm -f "$1.part"
    if [ -s "$2.part" ]; then mv "$2.part" "$2"; else rm -f "$2.part"; fi
}

# show_results FILE: a results.tsv (quantity symbol value error unit note) on stderr.
show_results() {
    awk -F'\t' 'NR > 1 { printf "  %-26s %-10s %-14s +- %-10s %s\n", $1, $2, $3, $4, $5 }' "$1" >&2
}
