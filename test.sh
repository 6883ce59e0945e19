#!/usr/bin/env bash
# Sets up, builds and runs every test of rheod: the style checks (scripts/lint.sh: clang-format
# on the C files, shellcheck on the shell scripts), the Release build (warnings are errors),
# the same tests under AddressSanitizer + UndefinedBehaviorSanitizer, the threaded step
# under ThreadSanitizer, and a short libFuzzer run of the protocol parser.  Ends with one
# line `rheod tests: N passed, M failed, K skipped` (skipped: a test that needs a service
# it cannot start here, exit 77, e.g. test_slurm when not root).
set -uo pipefail
cd "$(dirname "$0")" || exit 1
scripts/setup.sh || exit 1
jobs=$(nproc)
passed=0 failed=0 skipped=0

# ctest_count LOG: adds the "N tests failed out of M" of a ctest log to the totals; ctest
# counts a skipped test (exit 77) among the passed ones, listed under "did not run"
ctest_count() {
    local line total bad skip
    line=$(grep -E "tests passed, [0-9]+ tests? failed out of [0-9]+" "$1" | tail -n 1)
    if [ -z "$line" ]; then
        failed=$((failed + 1))
        return
    fi
    bad=$(sed -E 's/.* ([0-9]+) tests? failed out of.*/\1/' <<<"$line")
    total=$(sed -E 's/.*out of ([0-9]+).*/\1/' <<<"$line")
    skip=$(grep -cE '^[[:space:]]*[0-9]+ - .* \(Skipped\)$' "$1")
    passed=$((passed + total - bad - skip))
    failed=$((failed + bad))
    skipped=$((skipped + skip))
}

# Style, as two counted steps: clang-format over the C files, shellcheck over the shell
# scripts (scripts/lint.sh says which files and at which severity); a tool that is missing
# and could not be installed counts as skipped
for check in format shell; do
    echo "== style: scripts/lint.sh $check"
    scripts/lint.sh "$check"
    case $? in
    0) passed=$((passed + 1)) ;;
    77)
        echo "style check $check: skipped (tool missing)"
        skipped=$((skipped + 1))
        ;;
    *)
        echo "style check $check: FAILED"
        failed=$((failed + 1))
        ;;
    esac
done

echo "== tests (Release, -Werror)"
ctest --test-dir build --output-on-failure -j"$jobs" 2>&1 | tee build/ctest.log
ctest_count build/ctest.log

echo "== tests under AddressSanitizer + UndefinedBehaviorSanitizer"
if cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRHEOD_WERROR=ON \
        -DRHEOD_SANITIZE=address,undefined >/dev/null &&
    cmake --build build-asan -j"$jobs" >build-asan.log 2>&1; then
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
        ctest --test-dir build-asan --output-on-failure -j"$jobs" 2>&1 | tee build-asan/ctest.log
    ctest_count build-asan/ctest.log
else
    tail -n 30 build-asan.log
    echo "sanitizer build failed"
    failed=$((failed + 1))
fi

# The threaded step under ThreadSanitizer: a data race between the team's threads (or a
# barrier one thread skips) shows here, where a Release run may pass by luck of timing.
echo "== the threaded step under ThreadSanitizer (test_threads, test_checkpoint)"
if cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRHEOD_WERROR=ON \
        -DRHEOD_SANITIZE=thread >/dev/null &&
    cmake --build build-tsan -j"$jobs" --target test_threads test_checkpoint >build-tsan.log 2>&1; then
    for t in test_threads test_checkpoint; do
        TSAN_OPTIONS=halt_on_error=1 build-tsan/bin/$t >build-tsan/$t.log 2>&1
        rc=$?
        # gcc 12's TSan cannot start on kernels with more address-space randomisation than
        # it knows ("unexpected memory mapping"): the usual way round is to run it without
        # randomisation; where even that is not allowed (some containers), say so
        if [ $rc -ne 0 ] && grep -q "unexpected memory mapping" build-tsan/$t.log; then
            setarch "$(uname -m)" -R env TSAN_OPTIONS=halt_on_error=1 build-tsan/bin/$t \
                >build-tsan/$t.log 2>&1
            rc=$?
        fi
        if [ $rc -eq 0 ]; then
            tail -n 1 build-tsan/$t.log
            passed=$((passed + 1))
        elif grep -q "unexpected memory mapping" build-tsan/$t.log; then
            echo "$t under ThreadSanitizer: not run (TSan cannot start on this kernel)"
        else
            tail -n 40 build-tsan/$t.log
            echo "$t under ThreadSanitizer: FAILED"
            failed=$((failed + 1))
        fi
    done
else
    tail -n 30 build-tsan.log
    echo "ThreadSanitizer build failed"
    failed=$((failed + 1))
fi

# rheoview's threads (libmicrohttpd's, one per browser, and the protocol reader) share one
# state under a mutex: its browser test again with a TSan rheoview against the Release rheod.
echo "== rheoview under ThreadSanitizer (tests/test_rheoview.sh)"
if cmake --build build-tsan -j"$jobs" --target rheoview >>build-tsan.log 2>&1; then
    rv_tsan() {
        env RHEOVIEW="$PWD/build-tsan/bin/rheoview" TSAN_OPTIONS=halt_on_error=1 "$@" \
            bash tests/test_rheoview.sh build/bin >build-tsan/test_rheoview.log 2>&1
    }
    rv_tsan
    rc=$?
    if [ $rc -ne 0 ] && grep -q "unexpected memory mapping" build-tsan/test_rheoview.log; then
        rv_tsan setarch "$(uname -m)" -R
        rc=$?
    fi
    tail -n 1 build-tsan/test_rheoview.log
    if [ $rc -eq 0 ]; then
        passed=$((passed + 1))
    elif [ $rc -eq 77 ]; then
        echo "test_rheoview under ThreadSanitizer: skipped (no chromium)"
    else
        grep -E "^FAIL|ThreadSanitizer" build-tsan/test_rheoview.log | head -n 20
        echo "test_rheoview under ThreadSanitizer: FAILED"
        failed=$((failed + 1))
    fi
else
    tail -n 30 build-tsan.log
    echo "ThreadSanitizer build of rheoview failed"
    failed=$((failed + 1))
fi

secs=${RHEOD_FUZZ_SECONDS:-60}
# the time is shared: the protocol parser, the LAMMPS reader, the checkpoint loader
file_secs=$((secs / 3 > 0 ? secs / 3 : 1))
parse_secs=$((secs - 2 * file_secs > 0 ? secs - 2 * file_secs : 1))
echo "== fuzzing the protocol parser (libFuzzer, $parse_secs s)"
if cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DRHEOD_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null &&
    cmake --build build-fuzz -j"$jobs" --target fuzz_parse >build-fuzz.log 2>&1; then
    mkdir -p build-fuzz/corpus
    cp tests/fuzz_corpus/* build-fuzz/corpus/ 2>/dev/null || true
    if build-fuzz/bin/fuzz_parse -max_total_time="$parse_secs" -max_len=8192 build-fuzz/corpus \
        >build-fuzz/fuzz.log 2>&1; then
        tail -n 2 build-fuzz/fuzz.log
        echo "fuzz_parse: no crash in $parse_secs s"
        passed=$((passed + 1))
    else
        tail -n 40 build-fuzz/fuzz.log
        echo "fuzz_parse: FAILED"
        failed=$((failed + 1))
    fi
else
    tail -n 30 build-fuzz.log
    failed=$((failed + 1))
fi

# The file readers: seeds are files rheod wrote (n = 12); the checkpoint loader is driven
# as the daemon drives it (HDF5 reads a file first in a child process, core/io/isolate.h)
for t in lammps:tests/fuzz_corpus_lammps checkpoint:tests/fuzz_corpus_ckpt; do
    name=fuzz_${t%%:*}
    echo "== fuzzing the ${t%%:*} reader (libFuzzer, $file_secs s)"
    if cmake --build build-fuzz -j"$jobs" --target "$name" >"build-fuzz/$name.build.log" 2>&1; then
        mkdir -p "build-fuzz/corpus_$name"
        cp "${t#*:}"/* "build-fuzz/corpus_$name/"
        len=8192 # a checkpoint of 12 disks is 90 kB
        [ "$name" = fuzz_checkpoint ] && len=131072
        if (cd build-fuzz && "bin/$name" -max_total_time="$file_secs" -max_len=$len \
            "corpus_$name" >"$name.log" 2>&1); then
            tail -n 1 "build-fuzz/$name.log"
            echo "$name: no crash in $file_secs s"
            passed=$((passed + 1))
        else
            tail -n 40 "build-fuzz/$name.log"
            echo "$name: FAILED"
            failed=$((failed + 1))
        fi
    else
        tail -n 30 "build-fuzz/$name.build.log"
        failed=$((failed + 1))
    fi
done

echo "rheod tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
