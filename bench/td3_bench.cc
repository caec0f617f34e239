// One full TD3 update step (agents/td3/td3.h), on a fixed minibatch of 256:
//   TD3Update/hidden:256  Hopper sizes: obs 11, act 3, actor and critics 256-256
//   TD3Update/hidden:64   Pendulum sizes: obs 3, act 1, 64-64
//   TD3Update/hidden:256/threads:2   the Hopper update with TD3Options::threads = 2 (the twin
//                                    critics on two threads; bit-identical results)
// An Update is target smoothing, both target critics, both critics' forward, backward and Adam
// steps, and — on every policy_frequency-th (2nd) call — the actor update and the three Polyak
// updates. Each benchmark iteration runs policy_frequency = 2 Updates (one critic-only, one with
// the delayed actor and targets) and reports half their wall time as its manual time, so the
// Time column is the mean wall time of ONE update with the delayed part averaged in (the CPU
// column is google-benchmark's own, per iteration: TWO updates). Replay sampling
// is not included (ReplayBuffer::Sample of 256 transitions is timed separately, ReplaySample/…).
// CleanRL's other settings (lr 3e-4, γ 0.99, τ 0.005, policy noise 0.2 / clip 0.5).
// The machine is shared: compare figures of one run, e.g. --benchmark_repetitions=9
// --benchmark_enable_random_interleaving=true and the medians (bench/run_td3_comparison.sh does
// this against PyTorch). FLOPS counts the matrix products of an update (UpdateFlops) per second
// of wall time, cpu_FLOPS per second of process CPU time; nn_bench has the machine's GEMM rates.
// The `cpu_us` counter is the process CPU time per update (both threads for threads:2): a
// one-thread wall time above it means the core was shared with other work. `caller_cpu_us` is
// the calling thread's CPU time per update: for threads:2 its share of the work, the wall time
// the update would take if the worker had a core of its own and never made the caller wait.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <chrono>
#include <ctime>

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

// CPU time of the whole process (every thread), and of the calling thread, in seconds.
double CpuSeconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double ProcessCpuSeconds() {
  return CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
}
double ThreadCpuSeconds() {
  return CpuSeconds(CLOCK_THREAD_CPUTIME_ID);
}

// FLOPs of the matrix products of one forward pass (2·in·out·B per layer), and of one backward
// pass: dW for every layer when `param_grads`, dX for every layer but the first, and for the
// first too when `input_grad` (element-wise work is not counted).
double ForwardFlops(const mnemo::nn::Mlp& net, double b) {
  double f = 0.0;
  for (int l = 0; l < net.num_layers(); ++l) f += 2.0 * net.layer_in(l) * net.layer_out(l) * b;
  return f;
}
double BackwardFlops(const mnemo::nn::Mlp& net, double b, bool param_grads, bool input_grad) {
  double f = 0.0;
  for (int l = 0; l < net.num_layers(); ++l) {
    const double mnk = 2.0 * net.layer_in(l) * net.layer_out(l) * b;
    if (param_grads) f += mnk;
    if (l > 0 || input_grad) f += mnk;
  }
  return f;
}
// The products of one TD3 update, the delayed part averaged in: μ' and both target critics;
// both critics forward and backward; every policy_frequency-th update μ forward, Q1 forward and
// backward to its input (no parameter gradients), μ backward.
double UpdateFlops(TD3& a, double b) {
  const double critic = ForwardFlops(a.qf1(), b) + BackwardFlops(a.qf1(), b, true, false);
  const double actor = ForwardFlops(a.actor(), b) + ForwardFlops(a.qf1(), b) +
                       BackwardFlops(a.qf1(), b, false, true) +
                       BackwardFlops(a.actor(), b, true, false);
  return ForwardFlops(a.actor_target(), b) + 2.0 * ForwardFlops(a.qf1_target(), b) + 2.0 * critic +
         actor / a.options().policy_frequency;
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

void RunTD3Update(benchmark::State& state, int threads) {
  const int hidden = static_cast<int>(state.range(0));
  const Shape s = ShapeFor(hidden);
  TD3Options o = TD3Options::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {hidden, hidden};
  o.batch_size = 256;
  o.threads = threads;
  const Eigen::VectorXd low = Eigen::VectorXd::Constant(s.act, -1.0), high = -low;
  Rng init(1), rng(2), data(3);
  TD3 agent(s.obs, low, high, o, init);
  const ReplayBuffer rb = FilledBuffer(s, data);
  ReplayBatch batch(s.obs, s.act, o.batch_size);
  rb.Sample(rng, batch);
  for (int k = 0; k < 4; ++k) agent.Update(batch, rng);  // warm caches; even count
  const double cpu_start = ProcessCpuSeconds(), caller_start = ThreadCpuSeconds();
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < o.policy_frequency; ++k) benchmark::DoNotOptimize(agent.Update(batch, rng));
    benchmark::ClobberMemory();
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(elapsed.count() / o.policy_frequency);
  }
  const double updates = static_cast<double>(state.iterations()) * o.policy_frequency;
  const double cpu_us = (ProcessCpuSeconds() - cpu_start) * 1e6 / updates;
  const double flops = UpdateFlops(agent, static_cast<double>(o.batch_size));
  state.counters["cpu_us"] = cpu_us;
  state.counters["caller_cpu_us"] = (ThreadCpuSeconds() - caller_start) * 1e6 / updates;
  // GEMM FLOPs per second of wall time (manual time), and per second of process CPU time.
  state.counters["FLOPS"] =
      benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["cpu_FLOPS"] = flops / (cpu_us * 1e-6);
  state.counters["actor_updates"] =
      static_cast<double>(agent.num_actor_updates()) / static_cast<double>(agent.num_updates());
}
void BM_TD3Update(benchmark::State& state) {
  RunTD3Update(state, 1);
}
void BM_TD3UpdateThreads(benchmark::State& state) {
  RunTD3Update(state, static_cast<int>(state.range(1)));
}
// One thread (registered without the threads argument, so that the names stay
// TD3Update/hidden:256 and TD3Update/hidden:64), then threads = 2.
BENCHMARK(BM_TD3Update)
    ->Name("TD3Update")
    ->ArgName("hidden")
    ->Arg(256)
    ->Arg(64)
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime();
BENCHMARK(BM_TD3UpdateThreads)
    ->Name("TD3Update")
    ->ArgNames({"hidden", "threads"})
    ->Args({256, 2})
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
