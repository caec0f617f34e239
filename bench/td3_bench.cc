// One full TD3 update step (agents/td3/td3.h) on one thread, on a fixed minibatch of 256:
//   TD3Update/hidden:256  Hopper sizes: obs 11, act 3, actor and critics 256-256
//   TD3Update/hidden:64   Pendulum sizes: obs 3, act 1, 64-64
// An Update is target smoothing, both target critics, both critics' forward, backward and Adam
// steps, and — on every policy_frequency-th (2nd) call — the actor update and the three Polyak
// updates. Each benchmark iteration runs policy_frequency = 2 Updates (one critic-only, one with
// the delayed actor and targets) and reports half their wall time as its manual time, so the
// Time column is the mean wall time of ONE update with the delayed part averaged in (the CPU
// column is google-benchmark's own, per iteration: TWO updates). Replay sampling
// is not included (ReplayBuffer::Sample of 256 transitions is timed separately, ReplaySample/…).
// CleanRL's other settings (lr 3e-4, γ 0.99, τ 0.005, policy noise 0.2 / clip 0.5).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <chrono>

#include "agents/buffers/replay_buffer.h"
#include "agents/td3/td3.h"
#include "core/rng.h"

namespace {

using mnemo::Rng;
using mnemo::agents::ReplayBatch;
using mnemo::agents::ReplayBuffer;
using mnemo::agents::TD3;
using mnemo::agents::TD3Options;

struct Shape {
  int obs, act;
};
Shape ShapeFor(int hidden) {
  return hidden == 256 ? Shape{11, 3} : Shape{3, 1};
}

ReplayBuffer FilledBuffer(const Shape& s, Rng& rng) {
  ReplayBuffer rb(s.obs, s.act, 10'000);
  for (int k = 0; k < 10'000; ++k) {
    const Eigen::VectorXd obs = Eigen::VectorXd::NullaryExpr(s.obs, [&] { return rng.Normal(); });
    const Eigen::VectorXd act =
        Eigen::VectorXd::NullaryExpr(s.act, [&] { return rng.Uniform(-1.0, 1.0); });
    const Eigen::VectorXd next = Eigen::VectorXd::NullaryExpr(s.obs, [&] { return rng.Normal(); });
    rb.Add(obs, act, rng.Normal(), next, rng.Uniform01() < 0.01);
  }
  return rb;
}

void BM_TD3Update(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0));
  const Shape s = ShapeFor(hidden);
  TD3Options o = TD3Options::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {hidden, hidden};
  o.batch_size = 256;
  const Eigen::VectorXd low = Eigen::VectorXd::Constant(s.act, -1.0), high = -low;
  Rng init(1), rng(2), data(3);
  TD3 agent(s.obs, low, high, o, init);
  const ReplayBuffer rb = FilledBuffer(s, data);
  ReplayBatch batch(s.obs, s.act, o.batch_size);
  rb.Sample(rng, batch);
  for (int k = 0; k < 4; ++k) agent.Update(batch, rng);  // warm caches; even count
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < o.policy_frequency; ++k) benchmark::DoNotOptimize(agent.Update(batch, rng));
    benchmark::ClobberMemory();
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(elapsed.count() / o.policy_frequency);
  }
  state.counters["actor_updates"] =
      static_cast<double>(agent.num_actor_updates()) / static_cast<double>(agent.num_updates());
}
BENCHMARK(BM_TD3Update)
    ->Name("TD3Update")
    ->ArgName("hidden")
    ->Arg(256)
    ->Arg(64)
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime();

void BM_ReplaySample(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0));
  const Shape s = ShapeFor(hidden);
  Rng rng(2), data(3);
  const ReplayBuffer rb = FilledBuffer(s, data);
  ReplayBatch batch(s.obs, s.act, 256);
  for (auto _ : state) {
    rb.Sample(rng, batch);
    benchmark::DoNotOptimize(batch.obs.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ReplaySample)->Name("ReplaySample")->ArgName("hidden")->Arg(256)->Arg(64);

}  // namespace
