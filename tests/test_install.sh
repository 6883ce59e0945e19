# `cmake --install` into a temporary prefix, then everything docs/install.md promises of it:
# the layout; a small C program that prepares and shears a sample through the installed
# librheod, built with pkg-config and with find_package(rheod) (shared and static), which
# checks the physics (tests/install/sample.c); the installed daemon, rheoctl, rheoview (its
# page found from the installed bin/), and the protocol and campaign scripts finding their
# installed binaries, also after the prefix is moved; the man pages against the daemon's
# `help` and the programs' --help; bash completion against `help` and `get-param`; the
# systemd unit; the license headers.
#
# $1 is the build's bin/ (build/bin, or build-asan/bin: a sanitizer build's library is
# instrumented, so the program is built with the same -fsanitize flags).
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_install "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "$1/.." && pwd)
CACHE=$BUILD/CMakeCache.txt
dl_check "the build has a CMakeCache.txt" test -f "$CACHE" || dl_finish
VERSION=$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$CACHE")
SAN=$(sed -n 's/^RHEOD_SANITIZE:STRING=//p' "$CACHE")
SANFLAGS=
[ -n "$SAN" ] && SANFLAGS="-fsanitize=$SAN -fno-omit-frame-pointer"
[ -n "$SAN" ] && dl_note "sanitizer build ($SAN): the program is built with $SANFLAGS"

P=$DL_TMP/prefix
dl_check "cmake --install --prefix exits 0" \
    cmake --install "$BUILD" --prefix "$P" >"$DL_TMP/install.log" 2>&1 ||
    { tail -20 "$DL_TMP/install.log"; dl_finish; }

# ---- the layout ----
for f in bin/rheod bin/rheoctl bin/rheod-series bin/rheod-seed-scatter bin/rheod-script; do
    dl_check "installed: $f (executable)" test -x "$P/$f"
done
for f in include/rheod/sim.h include/rheod/params.h include/rheod/control.h \
    include/rheod/error.h lib/pkgconfig/rheod.pc lib/cmake/rheod/rheodConfig.cmake \
    lib/cmake/rheod/rheodConfigVersion.cmake lib/librheod.a share/man/man1/rheod.1 \
    share/man/man1/rheoctl.1 share/man/man7/rheod-protocol.7 \
    share/bash-completion/completions/rheoctl lib/systemd/system/rheod.service \
    share/rheod/protocols/common.sh share/rheod/protocols/installed.sh \
    share/rheod/campaign/lib.sh share/rheod/campaign/installed.sh share/doc/rheod/LICENSE; do
    dl_check "installed: $f" test -f "$P/$f"
done
dl_check "installed: lib/librheod.so (a shared object)" \
    sh -c "file -L '$P/lib/librheod.so' 2>/dev/null | grep -q 'shared object' || \
           readelf -h '$P/lib/librheod.so' | grep -q 'DYN'"
for f in "$SRC"/client/protocols/*.sh "$SRC"/client/campaign/*.sh; do
    d=$(basename "$(dirname "$f")")
    dl_check "installed: share/rheod/$d/$(basename "$f")" test -f "$P/share/rheod/$d/$(basename "$f")"
done
dl_check "no test program installed" test -z "$(find "$P/bin" -maxdepth 1 -name 'test_*')"
dl_check "the headers include only each other and the C library" \
    test -z "$(grep -h '^#include' "$P"/include/rheod/*.h | grep -vE '"(sim|params|control|error)\.h"|<std')"

# ---- the library through pkg-config ----
export PKG_CONFIG_PATH=$P/lib/pkgconfig
if command -v pkg-config >/dev/null; then
    dl_check "pkg-config: rheod is version $VERSION" test "$(pkg-config --modversion rheod)" = "$VERSION"
    # shellcheck disable=SC2046,SC2086
    dl_check "pkg-config: the sample program builds" \
        cc -std=c11 -Wall -Wextra -Werror $SANFLAGS $(pkg-config --cflags rheod) \
        "$SRC/tests/install/sample.c" -o "$DL_TMP/sample_pc" $(pkg-config --libs rheod) -lm \
        "-Wl,-rpath,$(pkg-config --variable=libdir rheod)"
    so=$(ldd "$DL_TMP/sample_pc" | sed -n 's/^[[:space:]]*librheod\.so[.0-9]* => \([^ ]*\).*/\1/p')
    dl_check "pkg-config: it links the installed librheod.so (${so:-none})" \
        test -n "$so" -a "$(readlink -f "$so")" = "$(readlink -f "$P/lib/librheod.so")"
    dl_check "pkg-config: it prepares and shears a sample: $("$DL_TMP/sample_pc" 2>&1 | tail -1)" \
        "$DL_TMP/sample_pc"
else
    dl_note "no pkg-config: that part is not checked"
fi

# ---- the library through find_package(rheod) ----
dl_check "find_package(rheod): the sample project configures" \
    cmake -S "$SRC/tests/install" -B "$DL_TMP/user" -DCMAKE_PREFIX_PATH="$P" \
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_C_FLAGS=$SANFLAGS" \
    "-DCMAKE_EXE_LINKER_FLAGS=$SANFLAGS" >"$DL_TMP/user.log" 2>&1 || tail -20 "$DL_TMP/user.log"
dl_check "find_package(rheod): it builds (rheod::rheod and rheod::rheod_static)" \
    cmake --build "$DL_TMP/user" >>"$DL_TMP/user.log" 2>&1 || tail -20 "$DL_TMP/user.log"
dl_check "find_package(rheod): the shared one prepares and shears a sample" "$DL_TMP/user/sample"
dl_check "find_package(rheod): the static one too, without librheod.so" \
    sh -c "'$DL_TMP/user/sample_static' && ! ldd '$DL_TMP/user/sample_static' | grep -q librheod"
dl_check "both give the same numbers (one core, deterministic)" \
    test "$("$DL_TMP/user/sample" | tail -1)" = "$("$DL_TMP/user/sample_static" | tail -1)"

# ---- the installed programs ----
dl_check "installed rheoctl --help" sh -c "'$P/bin/rheoctl' --help | grep -q '^usage: rheoctl'"
dl_check "installed rheod --version is $VERSION" sh -c "'$P/bin/rheod' --version 2>&1 | grep -q '$VERSION'"
dl_check "installed protocol script --help" \
    sh -c "bash '$P/share/rheod/protocols/flow-curve.sh' --help | grep -q 'flow-curve'"
dl_check "rheod-script lists the scripts" \
    sh -c "'$P/bin/rheod-script' --list | grep -qx '  flow-curve' && '$P/bin/rheod-script' --list | grep -qx '  run-campaign'"
dl_check "rheod-script runs one (--help)" sh -c "'$P/bin/rheod-script' creep-recovery --help | grep -q creep"
dl_check "rheod-script: an unknown name is refused" ! "$P/bin/rheod-script" common

# the scripts find the installation's rheoctl/rheod, not the build's, not PATH's
found_ctl() {
    env -u RHEOCTL PATH=/usr/bin:/bin bash -c ". '$1/share/rheod/protocols/common.sh'; find_rheoctl; echo \$RHEOCTL"
}
found_bins() {
    env -u RHEOD -u RHEOCTL PATH=/usr/bin:/bin bash -c ". '$1/share/rheod/campaign/lib.sh'; find_bins; echo \$RHEOD \$RHEOCTL"
}
dl_check "protocol scripts find the installed rheoctl ($(found_ctl "$P"))" \
    test "$(found_ctl "$P")" = "$P/bin/rheoctl"
dl_check "campaign scripts find the installed rheod and rheoctl" \
    test "$(found_bins "$P")" = "$P/bin/rheod $P/bin/rheoctl"

# ---- the installed daemon: help against the man pages and the completion ----
DL_BIN=$P/bin
dl_check "the installed daemon starts" dl_start || dl_finish
dl_check "a protocol script talks to it through the installed rheoctl" \
    env -u RHEOCTL PATH=/usr/bin:/bin bash -c ". '$P/share/rheod/protocols/common.sh'; CONN=(--socket '$DL_SOCK'); connect"
if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null; then
    dl_check "the installed converter answers --help" sh -c "'$P/bin/rheod-h5md-flat' --help | grep -qi mdanalysis"
else
    dl_note "no python3 with h5py: the installed converter is not tried"
fi
if command -v python3 >/dev/null; then
    dl_check "the installed Python client talks to it (status state)" \
        env PYTHONPATH="$P/share/rheod/python" python3 -c "import sys, rheod
with rheod.Client(sys.argv[1]) as c:
    sys.exit(0 if 'state' in c.cmd('status') else 1)" "$DL_SOCK"
else
    dl_note "no python3: the installed Python client is not tried"
fi

dl_oneshot help | grep '^# ' >"$DL_TMP/help.lines"
awk '{print $2}' "$DL_TMP/help.lines" | sort >"$DL_TMP/names.help"
dl_check "help lists commands" test -s "$DL_TMP/names.help"
MAN7=$P/share/man/man7/rheod-protocol.7
sed -n 's/^\.SS \([a-z-]*\)$/\1/p' "$MAN7" | sort >"$DL_TMP/names.man"
missing=$(comm -23 "$DL_TMP/names.help" "$DL_TMP/names.man" | tr '\n' ' ')
extra=$(comm -13 "$DL_TMP/names.help" "$DL_TMP/names.man" | grep -vE '^(events|data-streams|error-words)$' | tr '\n' ' ')
dl_check "rheod-protocol(7): every command of help has a section (missing: ${missing:-none})" test -z "$missing"
dl_check "rheod-protocol(7): no section for a command help does not have (extra: ${extra:-none})" \
    test -z "$extra"
n_bad=0
while read -r name; do
    # the "Usage: NAME ARGS" line under the command's .SS, fonts and escapes taken out
    man_usage=$(awk -v h=".SS $name" '
        $0 == h { f = 1; next }
        f && /^\.S[SH] / { exit }
        f && /^Usage: / { sub(/^Usage: /, ""); gsub(/\\f[BRI]/, ""); gsub(/\\e/, "\\"); print; exit }' "$MAN7")
    help_usage=$(grep "^# ${name}[ ]" "$DL_TMP/help.lines" | sed 's/^# //; s/ -- .*//')
    if [ "$man_usage" != "$help_usage" ]; then
        n_bad=$((n_bad + 1))
        echo "#    $name: man '$man_usage', help '$help_usage'"
    fi
done <"$DL_TMP/names.help"
dl_check "rheod-protocol(7): each command's usage line is help's ($n_bad differ)" test "$n_bad" = 0
while read -r w; do
    grep -q "^\\\\fB$w\\\\fR\$" "$MAN7" || echo "$w" >>"$DL_TMP/words.missing"
done < <(sed -n 's/.*X([A-Z]*, *-[0-9]*, *"\([a-z-]*\)".*/\1/p' "$SRC/core/error/error.h")
missing=$(cat "$DL_TMP/words.missing" 2>/dev/null | tr '\n' ' ')
dl_check "rheod-protocol(7): every error word is described (missing: ${missing:-none})" \
    test ! -s "$DL_TMP/words.missing"

# every option of the programs' --help is on their man page
man_opts() { sed 's/\\-/-/g' "$1"; }
for prog in rheod rheoctl; do
    page=$P/share/man/man1/$prog.1
    opts=$("$P/bin/$prog" --help 2>&1 | grep -oE -- '--[a-z][a-z-]*' | sort -u)
    dl_check "$prog --help names options" test -n "$opts"
    miss=
    for o in $opts; do man_opts "$page" | grep -qE -- "$o([^a-z-]|\$)" || miss="$miss $o"; done
    dl_check "$prog(1) describes every option of --help (missing:${miss:- none})" test -z "$miss"
done
if command -v groff >/dev/null; then
    for page in "$P"/share/man/man1/rheod.1 "$P"/share/man/man1/rheoctl.1 "$MAN7"; do
        dl_check "groff reads $(basename "$page") without a warning" \
            test -z "$(groff -man -ww -z "$page" 2>&1)"
    done
else
    dl_note "no groff: the man pages are not rendered"
fi

# bash completion: sourced, it completes a command, a key, and knows what the daemon knows
COMPL=$P/share/bash-completion/completions/rheoctl
complete_words() { # complete_words WORD... : the completions of the last word
    bash -c '. "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _rheoctl; printf "%s\n" "${COMPREPLY[@]}"' \
        _ "$COMPL" "$@"
}
dl_check "completion: 'rheoctl set-pa' gives set-param" test "$(complete_words rheoctl set-pa)" = set-param
dl_check "completion: 'rheoctl -s S get-' gives the get- commands" \
    test "$(complete_words rheoctl -s S get- | sort | tr '\n' ' ')" = "$(grep '^get-' "$DL_TMP/names.help" | tr '\n' ' ')"
dl_check "completion: 'rheoctl set-param ze' gives zeta=" test "$(complete_words rheoctl set-param ze)" = zeta=
dl_check "completion: 'rheoctl set-param preset=lammps' gives the two lammps presets" \
    test "$(complete_words rheoctl set-param preset=lammps | tr '\n' ' ')" = "preset=lammps2013 preset=lammps2013-step "
dl_check "completion: 'rheoctl --so' gives --socket" test "$(complete_words rheoctl --so)" = --socket
complete_words rheoctl "" | grep -vx follow | sort >"$DL_TMP/names.compl"
dl_check "completion: its commands are exactly help's" cmp -s "$DL_TMP/names.compl" "$DL_TMP/names.help"
dl_oneshot get-param | head -1 | tr ' ' '\n' | sed -n 's/=.*//p' | grep -vxE 'step|preset' | sort >"$DL_TMP/keys.daemon"
complete_words rheoctl set-param "" | sed 's/=$//' | grep -vx preset | sort >"$DL_TMP/keys.compl"
dl_check "completion: its set-param keys are exactly get-param's ($(wc -l <"$DL_TMP/keys.daemon"))" \
    cmp -s "$DL_TMP/keys.compl" "$DL_TMP/keys.daemon"

streams=$(dl_oneshot "subscribe nope every=1" | sed -n 's/.*(streams: *\(.*\))$/\1/p' | tr ' ' '\n' | sort)
dl_check "completion: 'rheoctl follow ' gives the daemon's streams ($(paste -s -d " " - <<<"$streams"))" \
    test -n "$streams" -a "$(complete_words rheoctl follow "" | sort)" = "$streams"

# rheoview, installed, finds its page beside its installed bin/
if [ -x "$P/bin/rheoview" ] && command -v curl >/dev/null; then
    "$P/bin/rheoview" --socket "$DL_SOCK" --listen 127.0.0.1:0 >"$DL_TMP/rv.out" 2>"$DL_TMP/rv.err" &
    RV=$!
    url=
    for _ in $(seq 1 100); do
        url=$(grep -o 'http://[^ ]*' "$DL_TMP/rv.out" 2>/dev/null | head -1)
        [ -n "$url" ] && break
        kill -0 $RV 2>/dev/null || break
        sleep 0.05
    done
    dl_check "installed rheoview serves its page ($url)" \
        sh -c "curl -sf --max-time 10 '$url' | grep -qi '<html'"
    kill -TERM $RV 2>/dev/null
    wait $RV 2>/dev/null
else
    dl_note "no rheoview (libmicrohttpd) or no curl: its page is not checked"
fi
dl_stop

# ---- a moved prefix: everything above is relative to it ----
mv "$P" "$DL_TMP/moved"
M=$DL_TMP/moved
dl_check "moved prefix: the scripts find the moved rheoctl" test "$(found_ctl "$M")" = "$M/bin/rheoctl"
dl_check "moved prefix: and the moved rheod" test "$(found_bins "$M")" = "$M/bin/rheod $M/bin/rheoctl"
if command -v pkg-config >/dev/null; then
    dl_check "moved prefix: rheod.pc's libdir follows it" \
        test "$(PKG_CONFIG_PATH=$M/lib/pkgconfig pkg-config --variable=libdir rheod)" -ef "$M/lib"
fi
dl_check "moved prefix: rheod-script still runs the scripts" \
    sh -c "'$M/bin/rheod-script' flow-curve --help | grep -q flow-curve"

# ---- the systemd unit ----
UNIT=$M/lib/systemd/system/rheod.service
dl_check "rheod.service keeps the socket in its runtime directory" \
    sh -c "grep -qx 'RuntimeDirectory=rheod' '$UNIT' && grep -q -- '--socket /run/rheod/' '$UNIT'"
dl_check "rheod.service runs the rheod of the prefix installed to" grep -q "^ExecStart=$P/bin/rheod " "$UNIT"
if command -v systemd-analyze >/dev/null; then
    # verify checks that ExecStart is executable: point it at the moved prefix
    mkdir -p "$DL_TMP/unit"
    sed "s#$P/bin/#$M/bin/#" "$UNIT" >"$DL_TMP/unit/rheod.service"
    dl_check "systemd-analyze verify accepts rheod.service" \
        systemd-analyze verify --man=no "$DL_TMP/unit/rheod.service"
else
    dl_note "no systemd-analyze: the unit is not verified"
fi

# ---- the license ----
dl_check "LICENSE is the GPL, version 3" grep -q "GNU GENERAL PUBLIC LICENSE" "$SRC/LICENSE"
dl_check "the README states the license" grep -q "GPL-3.0-or-later" "$SRC/README.md"
for f in lib/pkgconfig/rheod.pc lib/cmake/rheod/rheodConfig.cmake share/man/man1/rheod.1 \
    share/man/man1/rheoctl.1 share/man/man7/rheod-protocol.7 \
    share/bash-completion/completions/rheoctl lib/systemd/system/rheod.service \
    include/rheod/sim.h include/rheod/params.h include/rheod/control.h include/rheod/error.h \
    bin/rheod-script share/rheod/protocols/installed.sh; do
    dl_check "SPDX header in $f" grep -q "SPDX-License-Identifier: GPL-3.0-or-later" "$M/$f"
done
dl_finish
