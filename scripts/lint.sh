#!/usr/bin/env bash
# Style checks of rheod, run by ./test.sh as two counted steps (or alone, from anywhere):
#   scripts/lint.sh format   clang-format --dry-run -Werror (the repository's .clang-format)
#                            over every tracked C source and header
#   scripts/lint.sh shell    shellcheck over every tracked shell script: *.sh, and any tracked
#                            file whose first line is a bash/sh shebang (test.sh, demo.sh,
#                            .ci/run, dist/rheod-script.in, ...)
#   scripts/lint.sh files    the two lists, for a look
# Vendored code (any path with a vendor/ folder) is not ours to restyle and is left out.
#
# The shell step runs shellcheck at severity info (every finding but the "style" ones), as
# bash, with these checks off, each for a reason that holds for the whole tree:
#   SC2016  '$x' in single quotes: the scripts hand awk, gnuplot and sed programs in single
#           quotes on purpose (their $1, $x are theirs, not the shell's)
#   SC1091  a sourced file shellcheck is not following: the libraries (common.sh,
#           daemon_lib.sh, lib.sh) are found through $0 / BASH_SOURCE at run time
#   SC2317  "unreachable" code: functions run only from a trap or through a variable
#           (cleanup handlers, a campaign's engine) look unreachable to shellcheck
#   SC2034  "unused" variable: the variables the sourced libraries read (PREPARE, PARAMS,
#           OUT, SHIFT, ...) are set in one file and read in another
# Anything else is either fixed or carries its own `# shellcheck disable=SCxxxx` with the
# reason beside it.
# Exit: 0 clean, 1 findings, 77 the tool is missing (test.sh counts it skipped).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1

SHELLCHECK_OPTS_RHEOD=(-s bash -S info -e SC2016 -e SC1091 -e SC2317 -e SC2034)

# tracked files, or (a tree that is not a git checkout, e.g. a release tarball) every file
# outside the build folders
tracked() {
    if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
        git ls-files "$@"
    else
        local args=() p
        for p in "$@"; do args+=(-o -name "$p"); done
        [ $# -gt 0 ] || args=(-o -name '*')
        find . -path './build*' -prune -o -path './.git' -prune -o -type f \( "${args[@]:1}" \) \
            -print | sed 's|^\./||'
    fi
}

c_files() {
    tracked '*.c' '*.h' | grep -v '/vendor/'
}

shell_files() {
    {
        tracked '*.sh'
        tracked | while IFS= read -r f; do
            [ -f "$f" ] || continue
            head -n 1 "$f" 2>/dev/null | grep -qE '^#!(/usr)?/bin/(env )?(ba)?sh' && printf '%s\n' "$f"
        done
    } | grep -v '/vendor/' | sort -u
}

case ${1:-} in
format)
    if ! command -v clang-format >/dev/null 2>&1; then
        echo "clang-format not found (apt-get install clang-format)"
        exit 77
    fi
    mapfile -t files < <(c_files)
    [ ${#files[@]} -gt 0 ] || { echo "no C files found"; exit 1; }
    log=$(mktemp)
    trap 'rm -f "$log"' EXIT
    if clang-format --dry-run -Werror --style=file "${files[@]}" 2>"$log"; then
        echo "clang-format: ${#files[@]} C files follow .clang-format"
    else
        bad=$(grep -oE '^[^:]+\.[ch]:' "$log" | sort -u | wc -l)
        grep -E '^[^:]+\.[ch]:[0-9]+:[0-9]+: error' "$log" | head -n 20
        echo "clang-format: $bad of ${#files[@]} C files differ from .clang-format" \
            "(clang-format --dry-run FILE shows where; clang-format -i FILE fixes it)"
        exit 1
    fi
    ;;
shell)
    if ! command -v shellcheck >/dev/null 2>&1; then
        echo "shellcheck not found (apt-get install shellcheck)"
        exit 77
    fi
    mapfile -t files < <(shell_files)
    [ ${#files[@]} -gt 0 ] || { echo "no shell scripts found"; exit 1; }
    if shellcheck "${SHELLCHECK_OPTS_RHEOD[@]}" "${files[@]}"; then
        echo "shellcheck: ${#files[@]} shell scripts clean (${SHELLCHECK_OPTS_RHEOD[*]})"
    else
        echo "shellcheck: findings in the shell scripts above (${SHELLCHECK_OPTS_RHEOD[*]})"
        exit 1
    fi
    ;;
files)
    c_files
    shell_files
    ;;
*)
    sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'
    [ "${1:-}" = --help ] || exit 2
    ;;
esac
