#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer) into build-fuzz/
# and runs each for a bounded time. Fails when any target finds a crash, leak, sanitizer report or bug.
#   NMKIT_FUZZ_SECONDS   seconds per target (default 60; no time limit when NMKIT_FUZZ_RUNS is set)
#   NMKIT_FUZZ_RUNS      stop each target after this many executions instead (e.g. 10000000)
#   NMKIT_FUZZ_TARGETS   which targets (default: every fuzz/fuzz_*.cpp)
#   NMKIT_FUZZ_JOBS      parallel fuzzing processes per target (default 1)
# The corpus of each target grows in build-fuzz/corpus/TARGET (seeds: build-fuzz/seeds/, from
# make_seeds and ../shared/data); crashing inputs land in build-fuzz/artifacts/, logs in build-fuzz/logs/.
# Reproduce one: build-fuzz/bin/fuzz_obj build-fuzz/artifacts/fuzz_obj-crash-...
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh fuzz
max_runs="${NMKIT_FUZZ_RUNS:-}"
if [ -n "$max_runs" ]; then seconds="${NMKIT_FUZZ_SECONDS:-0}"; else seconds="${NMKIT_FUZZ_SECONDS:-60}"; fi
jobs="${NMKIT_FUZZ_JOBS:-1}"
shared="$(pwd)/../shared/data"

cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNMKIT_FUZZ=ON \
  -DNMKIT_BUILD_TESTS=OFF -DNMKIT_BUILD_BENCH=OFF \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build build-fuzz --target fuzz --parallel "$(nproc)"

rm -rf build-fuzz/seeds
build-fuzz/bin/make_seeds build-fuzz/seeds "$shared" >/dev/null
mkdir -p build-fuzz/artifacts build-fuzz/logs

targets="${NMKIT_FUZZ_TARGETS:-$(cd fuzz && ls fuzz_*.cpp | sed 's/\.cpp$//')}"
# Mesa/OIIO are not instrumented; UB in our code aborts (built with -fno-sanitize-recover).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
failed=()
for t in $targets; do
  kind="${t#fuzz_}"
  corpus="build-fuzz/corpus/$t"
  mkdir -p "$corpus"
  seeds="build-fuzz/seeds/$kind"
  [ -d "$seeds" ] || seeds=""
  extra=()
  [ -f "fuzz/$kind.dict" ] && extra+=("-dict=fuzz/$kind.dict")
  [ "$jobs" -gt 1 ] && extra+=("-fork=$jobs")
  [ -n "$max_runs" ] && extra+=("-runs=$max_runs")
  log="build-fuzz/logs/$t.log"
  if [ -n "$max_runs" ]; then echo "== $t: $max_runs executions"; else echo "== $t: ${seconds}s"; fi
  if build-fuzz/bin/"$t" -max_total_time="$seconds" -max_len=8192 -timeout=30 -rss_limit_mb=4096 \
      -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t-" "${extra[@]}" \
      "$corpus" $seeds >"$log" 2>&1; then
    runs=$(grep -a -E 'stat::number_of_executed_units' "$log" | awk '{s += $2} END {print s + 0}')
    echo "   ok: $runs executions, corpus $(ls "$corpus" | wc -l) inputs"
  else
    echo "   FAILED (log: $log):"
    grep -a -E 'ERROR|BUG|SUMMARY|Test unit written' "$log" | head -20 | sed 's/^/   /'
    failed+=("$t")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: failures in ${failed[*]}"
  exit 1
fi
echo "fuzz: all targets clean"
