#!/usr/bin/env bash
# One TD3 update, ours (bench/td3_bench) against PyTorch (bench/pytorch_td3_update.py), run
# interleaved for N rounds on a shared machine: each round runs td3_bench (TD3Update/hidden:256,
# hidden:64 and hidden:256/threads:2, medians of --benchmark_repetitions) and the PyTorch script
# (both sizes, both variants), alternating which goes first, and prints the round's ratios:
#   torch/ours (256)  PyTorch's median time per update over ours, Hopper sizes (> 1: ours faster)
#   torch/ours (64)   the same, Pendulum sizes
#   1t/2t (256)       ours on one thread over ours on two (TD3Options::threads = 2)
#   cpu torch/ours    the same ratios of process CPU time per update (one thread each), which
#                     other work on the machine disturbs less than wall time
#   1t cpu/2t caller cpu  one thread's CPU time per update over the calling thread's CPU time
#                     with threads:2: the two-thread speed-up if the worker had its own core and
#                     never made the caller wait (what 1t/2t shows on an idle machine, at best)
# then the median, min and max of every ratio over the rounds. Run by hand (not in CI).
#
# Usage: bench/run_td3_comparison.sh [ROUNDS] [BUILD_DIR]      (defaults: 5, build)
# Environment: PYTHON (default /usr/bin/python3, Debian's python3-torch), REPS (td3_bench
# repetitions per round, default 5), VARIANTS (default "cleanrl tuned"). OPENBLAS_CORETYPE is
# passed through to PyTorch as it is set (the script prints which OpenBLAS kernels ran); run it
# once with it set and once with `env -u OPENBLAS_CORETYPE` to compare.
set -euo pipefail

rounds=${1:-5}
build=${2:-build}
python=${PYTHON:-/usr/bin/python3}
reps=${REPS:-5}
variants=${VARIANTS:-cleanrl tuned}
here=$(cd "$(dirname "$0")" && pwd)
bench="$build/bench/td3_bench"

if ! [[ "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "run_td3_comparison.sh: ROUNDS must be a positive integer (got '$rounds')" >&2
  exit 2
fi
if [[ ! -x "$bench" ]]; then
  echo "run_td3_comparison.sh: no td3_bench at '$bench' (build the td3_bench target)" >&2
  exit 2
fi
if ! "$python" -c "import torch" 2>/dev/null; then
  echo "run_td3_comparison.sh: '$python' cannot import torch (apt-get install python3-torch)" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run_ours() {  # $1 = round
  "$bench" --benchmark_filter='^TD3Update/' --benchmark_repetitions="$reps" \
    --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
    --benchmark_format=json >"$tmp/ours_$1.json" 2>/dev/null
}
run_torch() {  # $1 = round
  for hidden in 256 64; do
    for variant in $variants; do
      "$python" "$here/pytorch_td3_update.py" --hidden "$hidden" --variant "$variant" \
        >"$tmp/torch_$1_${hidden}_${variant}.txt"
    done
  done
}

for ((r = 1; r <= rounds; ++r)); do
  if ((r % 2)); then run_ours "$r"; run_torch "$r"; else run_torch "$r"; run_ours "$r"; fi
done

head -n 7 "$tmp/torch_1_256_${variants%% *}.txt" | grep -E '^(torch|blas_loaded|openblas_config|openblas_corename|OPENBLAS)'

"$python" - "$tmp" "$rounds" $variants <<'EOF'
import json
import re
import statistics
import sys

tmp, rounds, variants = sys.argv[1], int(sys.argv[2]), sys.argv[3:]


def ours(r):
    """Median wall time (us) and CPU time per update of each TD3Update benchmark."""
    with open("%s/ours_%d.json" % (tmp, r)) as f:
        data = json.load(f)
    out = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].replace("/manual_time", "")
        out[name] = (b["real_time"], b.get("cpu_us", float("nan")),
                     b.get("caller_cpu_us", float("nan")))
    return out


def torch(r, hidden, variant, key="median_us"):
    with open("%s/torch_%d_%d_%s.txt" % (tmp, r, hidden, variant)) as f:
        return float(re.search(key + r"=([0-9.]+)", f.read()).group(1))


columns = []
for v in variants:
    columns += ["torch-%s/ours 256" % v, "torch-%s/ours 64" % v]
columns += ["1t/2t 256"]
columns += ["cpu " + c for c in columns[:-1]]
columns += ["1t cpu/2t caller cpu"]
rows = []
print("round  ours256_us ours64_us ours256x2_us  " + "  ".join(
    "torch%s_%s_us" % (h, v) for v in variants for h in (256, 64)) + "  | " + "  ".join(columns))
for r in range(1, rounds + 1):
    o = ours(r)
    t1, t64, t2 = (o["TD3Update/hidden:256"][0], o["TD3Update/hidden:64"][0],
                   o["TD3Update/hidden:256/threads:2"][0])
    torch_times = {(h, v): torch(r, h, v) for v in variants for h in (256, 64)}
    ratios = []
    for v in variants:
        ratios += [torch_times[(256, v)] / t1, torch_times[(64, v)] / t64]
    ratios.append(t1 / t2)
    c1, c64 = o["TD3Update/hidden:256"][1], o["TD3Update/hidden:64"][1]
    for v in variants:
        ratios += [torch(r, 256, v, "cpu_us") / c1, torch(r, 64, v, "cpu_us") / c64]
    ratios.append(c1 / o["TD3Update/hidden:256/threads:2"][2])
    rows.append(ratios)
    print("%5d  %10.1f %9.1f %12.1f  " % (r, t1, t64, t2) + "  ".join(
        "%14.1f" % torch_times[(h, v)] for v in variants for h in (256, 64)) + "  | " +
        "  ".join("%.2f" % x for x in ratios))
print("over %d rounds (median [min, max]):" % rounds)
for k, name in enumerate(columns):
    values = [row[k] for row in rows]
    print("  %-22s %.2f [%.2f, %.2f]" % (name, statistics.median(values), min(values), max(values)))
EOF
