#!/usr/bin/env bash
# libFuzzer targets of tests/fuzz/: the problem-file reader, the value/unit
# parser and the JSON result reader of `verify`.
#
#   bash scripts/fuzz.sh                  # regression run, then 60 s per target
#   FUZZ_SECONDS=600 bash scripts/fuzz.sh # longer
#   FUZZ_SECONDS=0 bash scripts/fuzz.sh   # regression run only
#
# Environment: FUZZ_SECONDS (60) per target; FUZZ_TARGETS (problem quantity
# result_json); FUZZ_BUILD_DIR (build-fuzz, relative to the project root);
# FUZZ_JOBS (nproc) for the build.
#
# 1. Builds the fuzzers with clang (-DSIDETRACK_FUZZ=ON: the library compiled
#    again with -fsanitize=fuzzer-no-link,address,undefined).
# 2. Regression: runs every fuzzer once over its committed corpus
#    (tests/fuzz/corpus/NAME/*, which holds the inputs of past crashes too),
#    without fuzzing.
# 3. Fuzzes each target for FUZZ_SECONDS on a copy of its corpus in a
#    temporary directory (the committed corpus is not touched), from the
#    project root (corpus files name problems/*.ini relative to it), and
#    prints the executions and the time of each run.
# Exits non-zero when a run crashes (sanitizer report, invariant trap,
# timeout, leak, out of memory); the crashing inputs (crash-*, leak-*,
# timeout-*, oom-*) are copied to tests/fuzz/crashes/NAME-*, with the log
# as NAME.log. After fixing the cause, add the input to the corpus:
#   cp tests/fuzz/crashes/NAME-crash-HASH tests/fuzz/corpus/NAME/regress-WHAT
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
seconds=${FUZZ_SECONDS:-60}
targets=${FUZZ_TARGETS:-problem quantity result_json}
build=${FUZZ_BUILD_DIR:-build-fuzz}
jobs=${FUZZ_JOBS:-$(nproc)}

command -v clang >/dev/null || { echo "fuzz.sh: clang not found (bash scripts/install-deps.sh)" >&2; exit 2; }

CC=clang cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSIDETRACK_FUZZ=ON -DSIDETRACK_TESTS=OFF \
  >/dev/null
fuzzers=()
for t in $targets; do fuzzers+=("fuzz_$t"); done
cmake --build "$build" -j"$jobs" --target "${fuzzers[@]}" >/dev/null

work=$(mktemp -d "${TMPDIR:-/tmp}/sidetrack-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
# the fuzzers make their scratch files under TMPDIR; a crash leaves them here
export TMPDIR="$work"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

max_len() { [ "$1" = problem ] && echo 65536 || echo 4096; }
bin() { echo "$build/tests/fuzz/fuzz_$1"; }

status=0

# ---- 2. regression over the committed corpora
for t in $targets; do
  log="$work/regress-$t.log"
  n=$(find "tests/fuzz/corpus/$t" -type f | wc -l)
  if "$(bin "$t")" -timeout=10 -rss_limit_mb=4096 "tests/fuzz/corpus/$t"/* </dev/null >"$log" 2>&1; then
    printf 'fuzz.sh: regression %-12s %4d inputs  ok\n' "$t" "$n"
  else
    printf 'fuzz.sh: regression %-12s %4d inputs  FAILED\n' "$t" "$n"
    grep -E 'Running:|ERROR|invariant|runtime error|SUMMARY' "$log" | tail -n 20 >&2 || true
    status=1
  fi
done

# ---- 3. fuzzing, FUZZ_SECONDS per target
if [ "$seconds" -gt 0 ]; then
  for t in $targets; do
    corpus="$work/corpus-$t" art="$work/artifacts-$t"
    mkdir -p "$corpus" "$art"
    cp "tests/fuzz/corpus/$t"/* "$corpus"/
    log="$work/fuzz-$t.log"
    dict=()
    [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
    start=$(date +%s%N)
    rc=0
    "$(bin "$t")" "$corpus" -max_total_time="$seconds" -max_len="$(max_len "$t")" -timeout=10 \
      -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="$art/" "${dict[@]}" \
      </dev/null >"$log" 2>&1 || rc=$?
    end=$(date +%s%N)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1 || true)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1 || true)
    added=$(sed -n 's/^stat::new_units_added: *//p' "$log" | tail -n 1 || true)
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -n 1 | cut -d' ' -f2 || true)
    secs=$(awk -v a="$start" -v b="$end" 'BEGIN { print (b - a) / 1e9 }')
    printf 'fuzz.sh: fuzz %-12s %10s execs in %6.1f s (%s/s), cov %s, %s new units, exit %d\n' \
      "$t" "${execs:-?}" "$secs" "${rate:-?}" "${cov:-?}" "${added:-?}" "$rc"
    # slow-unit-* files are reports, not failures
    found=$(find "$art" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | sort)
    if [ "$rc" -ne 0 ] || [ -n "$found" ]; then
      status=1
      grep -E 'ERROR|invariant|runtime error|SUMMARY|Test unit written' "$log" | tail -n 20 >&2 || true
      mkdir -p tests/fuzz/crashes
      cp "$log" "tests/fuzz/crashes/$t.log"
      for f in $found; do
        cp "$f" "tests/fuzz/crashes/$t-$(basename "$f")"
        echo "fuzz.sh: $t: saved tests/fuzz/crashes/$t-$(basename "$f")" >&2
      done
    fi
  done
fi

[ "$status" -eq 0 ] && echo "fuzz.sh: no crashes" || echo "fuzz.sh: FAILED (see tests/fuzz/crashes/)" >&2
exit "$status"
