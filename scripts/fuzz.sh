#!/usr/bin/env bash
# Fuzzes the oracle's request path with libFuzzer (fuzz/oracle_fuzzer.cc; issue 12) for N seconds:
#   scripts/fuzz.sh [SECONDS] [extra libFuzzer flags...]          (default 60 s)
# 1. configures build-fuzz with clang (CC/CXX, default clang-14/clang++-14), every target compiled
#    with -fsanitize=fuzzer-no-link,address,undefined, and builds only oracle_fuzzer;
# 2. runs it on fuzz/corpus/oracle/ with the dictionary fuzz/oracle.dict, new inputs going to a
#    scratch directory, crashes/timeouts/leaks to build-fuzz/artifacts/;
# 3. minimises corpus + new inputs (-merge=1, edges only) into fuzz/corpus/oracle/ (a few hundred
#    files).
# Needs clang and libclang-rt-dev (Debian: clang-14, libclang-rt-14-dev). CI needs neither: it
# replays the corpus with gcc (ctest OracleFuzzCorpus.Replay).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
jobs="${MNEMO_JOBS:-2}"
build=build-fuzz
corpus=fuzz/corpus/oracle
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1"
mkdir -p "$build"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_COMPILER="${CC:-clang-14}" -DCMAKE_CXX_COMPILER="${CXX:-clang++-14}" \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DMNEMO_FUZZ=ON -DMNEMO_BUILD_TESTS=OFF -DMNEMO_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$(command -v ccache || true)" > "$build/configure.log"
ninja -C "$build" -j "$jobs" oracle_fuzzer

mkdir -p "$corpus" "$build/artifacts"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
# New inputs go to the scratch directory (first directory), the corpus is read only; -timeout: a
# request within the documented limits answers within seconds even under the sanitizers.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
"$build/fuzz/oracle_fuzzer" "$scratch" "$corpus" -dict=fuzz/oracle.dict -max_total_time="$seconds" \
  -timeout=30 -rss_limit_mb=2560 -max_len=4096 -print_final_stats=1 \
  -artifact_prefix="$build/artifacts/" "$@"
# Keep the corpus minimal: the fewest inputs of both directories that reach every edge they reach
# (-merge=1 into an empty directory, counters and value profiles off), which replace the corpus.
before=$(find "$corpus" -type f | wc -l)
minimal="$(mktemp -d)"
trap 'rm -rf "$scratch" "$minimal"' EXIT
"$build/fuzz/oracle_fuzzer" -merge=1 -use_counters=0 -use_value_profile=0 "$minimal" "$corpus" \
  "$scratch" -timeout=30 -rss_limit_mb=2560 -max_len=4096 2>&1 | grep -E "MERGE-OUTER: [0-9]+ new files" || true
if [ -n "$(ls -A "$minimal")" ]; then
  find "$corpus" -type f -delete
  cp "$minimal"/* "$corpus"/
fi
after=$(find "$corpus" -type f | wc -l)
echo "fuzz.sh: corpus $corpus: $before files -> $after (minimised)"
