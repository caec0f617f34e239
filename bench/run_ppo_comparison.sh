#!/usr/bin/env bash
# One PPO minibatch step, ours (bench/ppo_bench: PPOUpdate/hidden:64 and hidden:256, medians of
# REPS repetitions) against PyTorch (bench/pytorch_ppo_update.py, both sizes, VARIANTS), run
# interleaved for ROUNDS rounds (alternating which goes first); prints each round's ratios
# PyTorch / ours (> 1: ours faster) and their median, min and max. Run by hand (not in CI).
#
# Usage: bench/run_ppo_comparison.sh [ROUNDS] [BUILD_DIR]      (defaults: 3, build)
# Environment: PYTHON (default /usr/bin/python3), REPS (default 5), VARIANTS (default "cleanrl tuned").
set -euo pipefail

rounds=${1:-3}
build=${2:-build}
python=${PYTHON:-/usr/bin/python3}
reps=${REPS:-5}
variants=${VARIANTS:-cleanrl tuned}
here=$(cd "$(dirname "$0")" && pwd)
bench="$build/bench/ppo_bench"

if ! [[ "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "run_ppo_comparison.sh: ROUNDS must be a positive integer (got '$rounds')" >&2
  exit 2
fi
[[ -x "$bench" ]] || { echo "run_ppo_comparison.sh: no ppo_bench at '$bench'" >&2; exit 2; }
"$python" -c "import torch" 2>/dev/null ||
  { echo "run_ppo_comparison.sh: '$python' cannot import torch (apt-get install python3-torch)" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run_ours() {
  "$bench" --benchmark_filter='^PPOUpdate/' --benchmark_repetitions="$reps" \
    --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
    --benchmark_format=json >"$tmp/ours_$1.json" 2>/dev/null
}
run_torch() {
  for hidden in 64 256; do
    for variant in $variants; do
      "$python" "$here/pytorch_ppo_update.py" --hidden "$hidden" --variant "$variant" \
        >"$tmp/torch_$1_${hidden}_${variant}.txt"
    done
  done
}
for ((r = 1; r <= rounds; ++r)); do
  if ((r % 2)); then run_ours "$r"; run_torch "$r"; else run_torch "$r"; run_ours "$r"; fi
done
grep -h "^blas_loaded\|^openblas_corename\|^OPENBLAS_CORETYPE" "$tmp"/torch_1_64_*.txt | sort -u
ROUNDS=$rounds VARIANTS=$variants TMP=$tmp "$python" - <<'PY'
import json, os, re, statistics
rounds, tmp, variants = int(os.environ["ROUNDS"]), os.environ["TMP"], os.environ["VARIANTS"].split()
ratios = {}
for r in range(1, rounds + 1):
    ours = {b["name"]: b["real_time"] for b in json.load(open(f"{tmp}/ours_{r}.json"))["benchmarks"]
            if b.get("aggregate_name") == "median"}
    line = [f"round {r}:"]
    for hidden in (64, 256):
        mine = ours[f"PPOUpdate/hidden:{hidden}_median"]
        for v in variants:
            text = open(f"{tmp}/torch_{r}_{hidden}_{v}.txt").read()
            torch_us = float(re.search(r"median_us=([0-9.]+)", text).group(1))
            key = f"torch({v})/ours ({hidden})"
            ratios.setdefault(key, []).append(torch_us / mine)
            line.append(f"{key} {torch_us:.0f}/{mine:.0f} = {torch_us / mine:.2f}")
    print("  ".join(line))
for key, xs in ratios.items():
    print(f"{key}: median {statistics.median(xs):.2f} [{min(xs):.2f}, {max(xs):.2f}]")
PY
