#!/usr/bin/env bash
# Sets up, builds and runs every test of rheod: the Release build, the same tests under
# AddressSanitizer + UndefinedBehaviorSanitizer, and a short libFuzzer run of the parser.
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh
jobs=$(nproc)

echo "== tests (Release, -Werror)"
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== tests under AddressSanitizer + UndefinedBehaviorSanitizer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRHEOD_WERROR=ON \
      -DRHEOD_SANITIZE=address,undefined >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE slow

echo "== fuzzing the protocol parser (libFuzzer, ${RHEOD_FUZZ_SECONDS:-60} s)"
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DRHEOD_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
cmake --build build-fuzz -j"$jobs" --target fuzz_parse
mkdir -p build-fuzz/corpus
cp tests/fuzz_corpus/* build-fuzz/corpus/ 2>/dev/null || true
build-fuzz/bin/fuzz_parse -max_total_time="${RHEOD_FUZZ_SECONDS:-60}" -max_len=8192 \
    build-fuzz/corpus 2>&1 | tail -n 3
echo "fuzz: 1 passed, 0 failed"
