// Retrieval (eq. 58 with the mixed similarity of eq. 19) for a batch of 256 query states against a
// trace of M items of dimension 17 (Humanoid-sized observations would be larger; 17 is Walker2d /
// HalfCheetah). The reference answers one query at a time; these figures are the baseline that
// the agents' batched kernels have to beat.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "core/rng.h"
#include "reference/retrieval.h"

namespace {

constexpr int kStateDim = 17;
constexpr int kActionDim = 6;
constexpr int kBatch = 256;

struct Problem {
  Eigen::MatrixXd queries;  // kBatch × d_s
  Eigen::MatrixXd keys;     // M × d_s
  Eigen::MatrixXd values;   // M × d_a
};

Problem MakeProblem(Eigen::Index m) {
  mnemo::Rng rng(17);
  auto normal = [&](Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd x(rows, cols);
    for (Eigen::Index j = 0; j < cols; ++j)
      for (Eigen::Index i = 0; i < rows; ++i) x(i, j) = rng.Normal();
    return x;
  };
  return {normal(kBatch, kStateDim), normal(m, kStateDim), normal(m, kActionDim)};
}

void RunBatch(benchmark::State& state, const mnemo::RetrievalOptions& options) {
  const Problem problem = MakeProblem(state.range(0));
  for (auto _ : state) {
    double checksum = 0.0;
    for (int q = 0; q < kBatch; ++q) {
      const Eigen::VectorXd query = problem.queries.row(q).transpose();
      const mnemo::RetrievalResult r =
          mnemo::Retrieve(query, problem.keys, problem.values, options);
      checksum += r.aggregate(0);
    }
    benchmark::DoNotOptimize(checksum);
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["M"] = static_cast<double>(state.range(0));
}

// every item weighted (k = 0), softmax weights
void BM_RetrieveBatch256_All(benchmark::State& state) {
  mnemo::RetrievalOptions options;
  options.weighting = mnemo::Weighting::kSoftmax;
  RunBatch(state, options);
}

// top-32 neighbours with the median-normalised softmax of eq. 21 (Alg. 3's retrieval)
void BM_RetrieveBatch256_Top32Median(benchmark::State& state) {
  mnemo::RetrievalOptions options;
  options.weighting = mnemo::Weighting::kMedianSoftmax;
  options.k = 32;
  RunBatch(state, options);
}

}  // namespace

BENCHMARK(BM_RetrieveBatch256_All)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RetrieveBatch256_Top32Median)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
