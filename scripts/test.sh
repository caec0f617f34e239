#!/usr/bin/env bash
# Builds and passes every test from a fresh clone (this is what CI runs, through .ci/run):
#   1. installs the Debian packages (scripts/install-deps.sh);
#   2. checks the formatting of every C++ file (clang-format --dry-run -Werror);
#   3. builds the default preset (Release -O2) and runs all of ctest, the `slow` label included;
#   4. builds every test executable and the mnemo binary under AddressSanitizer + UndefinedBehavior-
#      Sanitizer (preset `asan`, -O1 -g1, assertions on) and runs every test but the `slow` ones, with
#      a reduced RapidCheck count;
#   5. builds the threaded tests (vector env, registry, TD3 two-thread update) under ThreadSanitizer (preset `tsan`) and runs them.
# MNEMO_NO_SKIP=1 makes every test that cannot run its cross-check (POT, the mnemo binary) fail.
#   scripts/test.sh            all of it
#   scripts/test.sh --quick    steps 1-3 only (local runs)
set -euo pipefail
cd "$(dirname "$0")/.."
quick=0
[ "${1:-}" = "--quick" ] && quick=1
jobs="${MNEMO_JOBS:-$(nproc)}"
export MNEMO_NO_SKIP="${MNEMO_NO_SKIP:-1}"
start=$SECONDS
stage() { echo "== [$(( (SECONDS - start) / 60 ))m$(( (SECONDS - start) % 60 ))s] $*"; }

stage "dependencies"
bash scripts/install-deps.sh

stage "formatting (clang-format --dry-run -Werror)"
bash scripts/format.sh --check

# RapidCheck runs with a fixed seed unless the caller chose one (CI depth; see properties/).
export RC_PARAMS="${RC_PARAMS:-seed=20261213 max_success=100}"

stage "build (default preset)"
bash scripts/build.sh default
stage "tests (default preset)"
ctest --preset default -j "$jobs"

if [ "$quick" = 0 ]; then
  stage "build (asan preset: ASan + UBSan, -O1 -g1)"
  bash scripts/build.sh asan
  stage "tests under ASan + UBSan (all but slow; RapidCheck at 20 cases)"
  RC_PARAMS="seed=20261213 max_success=20" ctest --preset asan -j "$jobs"

  stage "build (tsan preset: ThreadSanitizer, the threaded tests)"
  bash scripts/build.sh tsan
  stage "threaded tests under ThreadSanitizer"
  ctest --preset tsan -j "$jobs"
fi
stage "done"
