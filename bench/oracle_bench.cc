// The oracle's request path, whole and in parts (issue 12, docs/oracle.md "Throughput"):
// HandleLine for a small op (gaussian_w2 on 8 dimensions) and a large one (sinkhorn 200 x 200, the
// defaults: log domain, ε = 0.1), and separately the parse of the line (ParseJson, and nlohmann's
// Json::parse it falls back to), the handler (fields read and the reference operator) and the
// serialization of the response. Requests are built from a fixed seed.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <string>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "cli/oracle/oracle.h"
#include "core/rng.h"

namespace mnemo::oracle {
namespace {

std::string NumberList(Rng& rng, int n, double lo, double hi) {
  std::string text = "[";
  for (int i = 0; i < n; ++i)
    text += fmt::format("{}{}", i > 0 ? ", " : "", FormatDouble(rng.Uniform(lo, hi)));
  return text + "]";
}

// Probabilities with entries in [0.5, 1.5] / sum.
std::string Simplex(Rng& rng, int n) {
  std::vector<double> w(static_cast<std::size_t>(n));
  double sum = 0.0;
  for (double& x : w) sum += (x = rng.Uniform(0.5, 1.5));
  std::string text = "[";
  for (int i = 0; i < n; ++i)
    text +=
        fmt::format("{}{}", i > 0 ? ", " : "", FormatDouble(w[static_cast<std::size_t>(i)] / sum));
  return text + "]";
}

std::string SmallLine() {
  Rng rng(20261221);
  return fmt::format(
      R"({{"id": 7, "op": "gaussian_w2", "mean_a": {}, "std_a": {}, "mean_b": {}, "std_b": {}}})",
      NumberList(rng, 8, -2, 2), NumberList(rng, 8, 0.1, 2), NumberList(rng, 8, -2, 2),
      NumberList(rng, 8, 0.1, 2));
}

std::string LargeLine() {
  Rng rng(20261222);
  std::string cost = "[";
  for (int i = 0; i < 200; ++i) cost += (i > 0 ? ", " : "") + NumberList(rng, 200, 0, 1);
  cost += "]";
  return fmt::format(R"({{"id": 7, "op": "sinkhorn", "a": {}, "b": {}, "cost": {}}})",
                     Simplex(rng, 200), Simplex(rng, 200), cost);
}

const std::string& Line(bool large) {
  static const std::string small = SmallLine();
  static const std::string big = LargeLine();
  return large ? big : small;
}

const char* OpName(bool large) {
  return large ? "sinkhorn" : "gaussian_w2";
}

void SetLabel(benchmark::State& state, bool large) {
  state.SetLabel(large ? "sinkhorn 200x200" : "gaussian_w2 d=8");
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(Line(large).size()));
}

void BM_HandleLine(benchmark::State& state) {
  const bool large = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(HandleLine(Line(large)));
  SetLabel(state, large);
}
BENCHMARK(BM_HandleLine)->Arg(0)->Arg(1);

void BM_Parse(benchmark::State& state) {
  const bool large = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(ParseJson(Line(large)));
  SetLabel(state, large);
}
BENCHMARK(BM_Parse)->Arg(0)->Arg(1);

// nlohmann's own parser, for comparison (what HandleLine used before the fast reader).
void BM_ParseNlohmann(benchmark::State& state) {
  const bool large = state.range(0) != 0;
  const std::string& line = Line(large);
  for (auto _ : state) benchmark::DoNotOptimize(Json::parse(line.begin(), line.end()));
  SetLabel(state, large);
}
BENCHMARK(BM_ParseNlohmann)->Arg(0)->Arg(1);

void BM_Handler(benchmark::State& state) {
  const bool large = state.range(0) != 0;
  const Json request = ParseJson(Line(large));
  const Op* op = FindOp(OpName(large));
  for (auto _ : state) benchmark::DoNotOptimize(op->handler(request));
  SetLabel(state, large);
}
BENCHMARK(BM_Handler)->Arg(0)->Arg(1);

void BM_Serialize(benchmark::State& state) {
  const bool large = state.range(0) != 0;
  const Json request = ParseJson(Line(large));
  const Json results = FindOp(OpName(large))->handler(request);
  const Json id = 7;
  for (auto _ : state) benchmark::DoNotOptimize(SerializeResponse(id, results));
  SetLabel(state, large);
}
BENCHMARK(BM_Serialize)->Arg(0)->Arg(1);

}  // namespace
}  // namespace mnemo::oracle
