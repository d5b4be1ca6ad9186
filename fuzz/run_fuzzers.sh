#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time.
#   fuzz/run_fuzzers.sh [SECONDS_PER_TARGET=60] [TARGET...]
# Seeds come from fuzz/corpus/<target>/ (copied, so new inputs do not land in the repository).
# A crash leaves its input under build/fuzz/artifacts/<target>/ and makes the script fail: keep it
# as tests/data/regressions/<target>/<name> so tests/test_file_robustness.cpp replays it.
# Installs nothing: clang and libclang-rt-dev come from scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(fuzz_csv fuzz_scenario_toml fuzz_filter_scan)
build=build/fuzz

command -v clang++ >/dev/null || { echo "run_fuzzers: clang++ not found (run scripts/setup.sh)" >&2; exit 1; }
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DIMFPHD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
  -DIMFPHD_BUILD_APPS=OFF -DIMFPHD_BUILD_TESTS=OFF -DIMFPHD_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j2 --target "${targets[@]}"

status=0
for t in "${targets[@]}"; do
  work="$build/corpus/$t"
  artifacts="$build/artifacts/$t"
  mkdir -p "$work" "$artifacts"
  cp -n fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  log="$build/$t.log"
  echo "run_fuzzers: $t for ${seconds}s" >&2
  if ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     "$build/fuzz/$t" -max_total_time="$seconds" -max_len=8192 -timeout=20 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$artifacts/" "$work" >"$log" 2>&1; then
    runs=$(grep -o 'Done [0-9]* runs' "$log" | tail -1 || true)
    echo "run_fuzzers: $t ok: ${runs:-?} in ${seconds}s, corpus $(ls "$work" | wc -l) inputs" >&2
  else
    status=1
    echo "run_fuzzers: $t FAILED; input kept in $artifacts/, log $log:" >&2
    grep -E 'ERROR|runtime error|invariant|SUMMARY' "$log" | head -20 >&2 || tail -30 "$log" >&2
  fi
done
exit $status
