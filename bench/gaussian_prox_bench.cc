// The Wasserstein–KL prox of eq. 15 (forward KL, closed form) and of App. C (reverse KL, bracketed
// root find) for diagonal Gaussians of dimension d_a ∈ {6, 17} (HalfCheetah, Humanoid).
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "core/rng.h"
#include "reference/gaussian_prox.h"

namespace {

mnemo::DiagGaussian RandomGaussian(Eigen::Index d, mnemo::Rng& rng) {
  mnemo::DiagGaussian g{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (Eigen::Index j = 0; j < d; ++j) {
    g.mean(j) = rng.Normal();
    g.std(j) = 0.1 + rng.Uniform01();
  }
  return g;
}

void Run(benchmark::State& state, mnemo::ProxKL direction) {
  mnemo::Rng rng(15);
  const mnemo::DiagGaussian hist = RandomGaussian(state.range(0), rng);
  const mnemo::DiagGaussian anchor = RandomGaussian(state.range(0), rng);
  for (auto _ : state) {
    const mnemo::GaussianProxResult r = mnemo::GaussianProx(hist, anchor, 0.5, direction);
    benchmark::DoNotOptimize(r.objective);
  }
  state.counters["d_a"] = static_cast<double>(state.range(0));
}

void BM_GaussianProxForward(benchmark::State& state) {
  Run(state, mnemo::ProxKL::kForward);
}
void BM_GaussianProxReverse(benchmark::State& state) {
  Run(state, mnemo::ProxKL::kReverse);
}

}  // namespace

BENCHMARK(BM_GaussianProxForward)->Arg(6)->Arg(17)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GaussianProxReverse)->Arg(6)->Arg(17)->Unit(benchmark::kMicrosecond);
