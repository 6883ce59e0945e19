#!/usr/bin/env bash
# Sets up, builds and runs every test of rheod: the Release build (warnings are errors),
# the same tests under AddressSanitizer + UndefinedBehaviorSanitizer, the threaded step
# under ThreadSanitizer, and a short libFuzzer run of the protocol parser.  Ends with one
# line `rheod tests: N passed, M failed`.
set -uo pipefail
cd "$(dirname "$0")"
scripts/setup.sh || exit 1
jobs=$(nproc)
passed=0 failed=0

# ctest_count LOG: adds the "N tests failed out of M" of a ctest log to the totals
ctest_count() {
    local line total bad
    line=$(grep -E "tests passed, [0-9]+ tests? failed out of [0-9]+" "$1" | tail -n 1)
    if [ -z "$line" ]; then
        failed=$((failed + 1))
        return
    fi
    bad=$(sed -E 's/.* ([0-9]+) tests? failed out of.*/\1/' <<<"$line")
    total=$(sed -E 's/.*out of ([0-9]+).*/\1/' <<<"$line")
    passed=$((passed + total - bad))
    failed=$((failed + bad))
}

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

secs=${RHEOD_FUZZ_SECONDS:-60}
echo "== fuzzing the protocol parser (libFuzzer, $secs s)"
if cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DRHEOD_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null &&
    cmake --build build-fuzz -j"$jobs" --target fuzz_parse >build-fuzz.log 2>&1; then
    mkdir -p build-fuzz/corpus
    cp tests/fuzz_corpus/* build-fuzz/corpus/ 2>/dev/null || true
    if build-fuzz/bin/fuzz_parse -max_total_time="$secs" -max_len=8192 build-fuzz/corpus \
        >build-fuzz/fuzz.log 2>&1; then
        tail -n 2 build-fuzz/fuzz.log
        echo "fuzz_parse: no crash in $secs s"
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

echo "rheod tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
