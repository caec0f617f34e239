#!/usr/bin/env bash
# Requests per second of `mnemo oracle` beside a plain Python/numpy loop (bench/python_oracle_loop.py)
# that reads the same lines with `json` and answers them with numpy and `json.dumps`:
#   small: gaussian_w2 on 8 dimensions;   large: sinkhorn 200 x 200 (log domain, the defaults).
# The request files are generated with a fixed seed; each round runs both programs on each file,
# interleaved, answers going to /dev/null; the figures are the median and the range over the rounds.
#   bench/oracle_throughput.sh [MNEMO_BINARY] [ROUNDS]     (default: build/cli/mnemo, 5 rounds)
# Environment: SMALL_REQUESTS (default 20000), LARGE_REQUESTS (default 20), PYTHON (a python3 with
# numpy; default /usr/bin/python3, Debian's python3-numpy).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
mnemo="${1:-$here/../build/cli/mnemo}"
rounds="${2:-5}"
python="${PYTHON:-/usr/bin/python3}"
small_n="${SMALL_REQUESTS:-20000}"
large_n="${LARGE_REQUESTS:-20}"
[ -x "$mnemo" ] || { echo "oracle_throughput.sh: no mnemo binary at '$mnemo'" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

"$python" - "$work" "$small_n" "$large_n" <<'PY'
import json, random, sys
work, small_n, large_n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rng = random.Random(20261221)
with open(f"{work}/small.jsonl", "w") as f:
    for i in range(small_n):
        f.write(json.dumps({"id": i, "op": "gaussian_w2",
                            "mean_a": [rng.gauss(0, 1) for _ in range(8)],
                            "std_a": [rng.uniform(0.1, 2) for _ in range(8)],
                            "mean_b": [rng.gauss(0, 1) for _ in range(8)],
                            "std_b": [rng.uniform(0.1, 2) for _ in range(8)]}) + "\n")
def simplex(n):
    w = [rng.uniform(0.5, 1.5) for _ in range(n)]
    s = sum(w)
    return [x / s for x in w]
with open(f"{work}/large.jsonl", "w") as f:
    for i in range(large_n):
        f.write(json.dumps({"id": i, "op": "sinkhorn", "a": simplex(200), "b": simplex(200),
                            "cost": [[rng.uniform(0, 1) for _ in range(200)] for _ in range(200)]})
                + "\n")
PY

# Seconds taken by "$@" < $input (answers discarded).
seconds() {
  local input="$1"
  shift
  local start end
  start=$(date +%s.%N)
  if ! "$@" < "$input" > /dev/null; then
    echo "oracle_throughput.sh: failed: $*" >&2
    return 1
  fi
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}

for case in small large; do
  n=$([ "$case" = small ] && echo "$small_n" || echo "$large_n")
  : > "$work/$case.rates"
  for ((r = 1; r <= rounds; ++r)); do
    t_mnemo=$(seconds "$work/$case.jsonl" "$mnemo" oracle)
    t_python=$(seconds "$work/$case.jsonl" "$python" "$here/python_oracle_loop.py")
    echo "$n $t_mnemo $t_python" >> "$work/$case.rates"
  done
  "$python" - "$case" "$work/$case.rates" <<'PY'
import statistics, sys
case, path = sys.argv[1], sys.argv[2]
rows = [tuple(map(float, line.split())) for line in open(path)]
mnemo = [n / t for n, t, _ in rows]
python = [n / t for n, _, t in rows]
ratio = [m / p for m, p in zip(mnemo, python)]
label = {"small": "gaussian_w2, 8 dimensions", "large": "sinkhorn 200 x 200"}[case]
fmt = lambda xs: f"{statistics.median(xs):10.1f}  [{min(xs):.1f}, {max(xs):.1f}]"
print(f"{label} ({int(rows[0][0])} requests, {len(rows)} rounds): requests/s, median [range]")
print(f"  mnemo oracle : {fmt(mnemo)}")
print(f"  python loop  : {fmt(python)}")
print(f"  ratio        : {statistics.median(ratio):10.2f}  [{min(ratio):.2f}, {max(ratio):.2f}]")
PY
done
