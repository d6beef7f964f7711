#!/usr/bin/env bash
# The whole test suite (CI runs it through .ci/run):
#   1. dependencies (Debian packages), then static checks: clang-format with
#      the committed .clang-format, cppcheck with the committed suppressions;
#   2. a Release build with -Wall -Wextra -Wshadow -Wconversion -Werror and
#      every CTest test;
#   3. the same tests in an AddressSanitizer + UndefinedBehaviorSanitizer
#      build (memory_flat excluded: ASan's quarantine grows by design);
#   4. valgrind memcheck of one simulate and one short optimise;
#   5. the libFuzzer targets over their corpora, then FUZZ_SECONDS (60) each.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)
SOURCES=(src/*.h src/*/*.c src/*/*.h include/*.h bench/*.c tests/*.c tests/fuzz/*.c tests/fuzz/*.h)

echo "== clang-format"
clang-format --dry-run -Werror "${SOURCES[@]}"
echo "== cppcheck"
cppcheck --quiet --enable=warning,performance,portability --std=c11 --error-exitcode=1 --inline-suppr \
  --suppressions-list=.cppcheck-suppressions -Iinclude -Isrc -Isrc/model -Isrc/solve src/

echo "== Release build, -Werror"
cmake -S . -B build-ci -DCMAKE_BUILD_TYPE=Release -DSIDETRACK_WERROR=ON >/dev/null
cmake --build build-ci -j"$jobs"
ctest --test-dir build-ci --output-on-failure -j"$jobs"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DSIDETRACK_WERROR=ON -DSIDETRACK_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp":print_suppressions=0 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -E memory_flat

echo "== valgrind"
bash scripts/valgrind.sh build-ci/sidetrack

echo "== fuzzing"
FUZZ_SECONDS=${FUZZ_SECONDS:-60} bash scripts/fuzz.sh
