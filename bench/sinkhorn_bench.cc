// Sinkhorn (eq. 16) between two uniform histograms on n random points of R^6 with squared Euclidean
// cost (Alg. 3 line 19's sample cost), ε = 0.1 · mean cost, to a marginal error of 1e-9, in both
// domains.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "core/rng.h"
#include "reference/sinkhorn.h"

namespace {

struct Problem {
  Eigen::VectorXd a, b;
  Eigen::MatrixXd cost;
};

Problem MakeProblem(Eigen::Index n) {
  mnemo::Rng rng(16);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6), one = Eigen::VectorXd::Ones(6);
  const Eigen::MatrixXd x = mnemo::SampleDiagGaussian(zero, one, n, rng);
  const Eigen::MatrixXd y = mnemo::SampleDiagGaussian(zero, one, n, rng);
  Problem p{Eigen::VectorXd::Constant(n, 1.0 / n), Eigen::VectorXd::Constant(n, 1.0 / n),
            Eigen::MatrixXd(n, n)};
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) p.cost(i, j) = (x.row(i) - y.row(j)).squaredNorm();
  return p;
}

void Run(benchmark::State& state, mnemo::SinkhornDomain domain) {
  const Problem p = MakeProblem(state.range(0));
  mnemo::SinkhornOptions options;
  options.epsilon = 0.1 * p.cost.mean();
  options.tol = 1e-9;
  options.max_iter = 100000;
  options.domain = domain;
  int iterations = 0;
  for (auto _ : state) {
    const mnemo::SinkhornResult r = mnemo::Sinkhorn(p.a, p.b, p.cost, options);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.transport_cost);
  }
  state.counters["n"] = static_cast<double>(state.range(0));
  state.counters["sweeps"] = iterations;
}

void BM_SinkhornPlain(benchmark::State& state) {
  Run(state, mnemo::SinkhornDomain::kPlain);
}
void BM_SinkhornLog(benchmark::State& state) {
  Run(state, mnemo::SinkhornDomain::kLog);
}

}  // namespace

BENCHMARK(BM_SinkhornPlain)->Arg(16)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SinkhornLog)->Arg(16)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);
