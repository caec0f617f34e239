// What Mnemo-π (agents/mnemo/mnemo_pi.h, its defaults) adds to a whole PPO iteration per
// environment step, at the setting: PPO on HalfCheetah-v4 with CleanRL's continuous
// settings (1 env × 2048 steps, 10 epochs × 32 minibatches of 64, 64-64 tanh), observations
// normalised (the statistics frozen after the warm-up, so every iteration sees the same numbers).
//
// PPOIterationMnemoPi/M:… — each benchmark iteration runs TWO PPO iterations from the same
// snapshot (agent, anchor, env seed, Rng): plain PPO, then PPO + Mnemo-π. Both roll out the same
// 2048 steps (the policy is the snapshot's; Mnemo-π only changes the update that follows), so the
// difference is Mnemo-π's own work — the actor's pass over the rollout, retrieval of all 2048
// states against the full memory, the alignment and the ratio's denominators, Apply in every
// minibatch, Store — and not a different trajectory's MuJoCo cost (which a comparison of two
// training runs also measures: the README gives both). The memory is full (M = 1024 — the default
// —, 10⁴, 10⁵) of the snapshot policy's states from other episodes (env seeds 1000 + i). Counters:
// `ppo_ms`, `mnemo_ms` = wall time of one iteration; `ppo_step_us`, `mnemo_step_us` = per
// environment step; `overhead` = mnemo_ms / ppo_ms − 1, and `overhead_cpu` the same in this
// thread's CPU time (robust when other jobs share the cores); `prepare_ms` = MnemoPi::
// PrepareRollout (π_θold over the rollout, retrieval, alignment, ℓ_j), `store_ms` = Store,
// `ppo_update_ms` / `mnemo_update_ms` = PPO::Update without / with the anchor; `mem` = |H| at
// retrieval, `w2` = the last mean W₂(π_θold, π^align).
// Not timed: restoring the snapshot. Not included in either: reward normalisation and the run
// files (a few µs per iteration). One thread; also linked into mnemo_bench.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>

#include "agents/mnemo/mnemo_pi.h"
#include "agents/ppo/ppo.h"
#include "agents/ppo/rollout_buffer.h"
#include "core/rng.h"
#include "envs/registry.h"
#include "envs/wrappers/normalize_observation.h"

namespace {

using mnemo::Rng;
using mnemo::agents::MnemoPi;
using mnemo::agents::MnemoPiOptions;
using mnemo::agents::PolicyKind;
using mnemo::agents::PPO;
using mnemo::agents::PPOOptions;
using mnemo::agents::RolloutBuffer;

double ThreadCpuSecondsNow() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// One rollout of buffer.num_steps() steps of one env from Reset(seed), as the on-policy loop
// collects it (Gaussian sample stored unclipped, clipped to [−1, 1] for the env; a truncated
// episode's final observation valued), then V(s_T).
void Rollout(PPO& ppo, mnemo::envs::Env& env, std::uint64_t seed, Rng& rng, RolloutBuffer& buf) {
  const int obs_dim = ppo.obs_dim(), act = ppo.action_dim();
  Eigen::MatrixXf obs(obs_dim, 1), a(act, 1), lp(1, 1), v(1, 1), final_v(1, 1);
  obs = env.Reset(seed).cast<float>();
  Eigen::VectorXd action(act);
  for (int t = 0; t < buf.num_steps(); ++t) {
    ppo.Sample(obs, rng, a, lp, v);
    buf.obs(t) = obs;
    buf.actions(t) = a;
    buf.log_probs(t) = lp;
    buf.values(t) = v;
    action = a.col(0).cast<double>().cwiseMax(-1.0).cwiseMin(1.0);
    mnemo::envs::StepResult step = env.Step(action);
    buf.rewards(t)(0, 0) = static_cast<float>(step.reward);
    buf.terminated(t)(0, 0) = step.terminated ? 1.0f : 0.0f;
    buf.truncated(t)(0, 0) = step.truncated ? 1.0f : 0.0f;
    buf.final_values(t)(0, 0) = 0.0f;
    if (step.terminated || step.truncated) {
      if (step.truncated && !step.terminated) {
        ppo.Value(step.observation.cast<float>(), final_v);
        buf.final_values(t)(0, 0) = final_v(0, 0);
      }
      obs = env.Reset(++seed).cast<float>();
    } else {
      obs = step.observation.cast<float>();
    }
  }
  ppo.Value(obs, buf.last_values());
}

void BM_PPOIterationMnemoPi(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  auto norm =
      std::make_unique<mnemo::envs::NormalizeObservation>(mnemo::envs::Make("HalfCheetah-v4"));
  mnemo::envs::NormalizeObservation& env = *norm;
  const int obs_dim = env.observation_space().dim(), act = env.action_space().dim();
  PPOOptions o = PPOOptions::CleanRLContinuous();
  Rng init(1);
  PPO ppo(obs_dim, act, PolicyKind::kDiagGaussian, o, init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  MnemoPiOptions mo = MnemoPiOptions::Default();
  mo.memory.capacity = m;

  // Fill the memory: rollouts of the snapshot policy, every state stored, the coupling off; the
  // observation statistics are frozen after that.
  std::string agent_blob, anchor_blob;
  {
    MnemoPiOptions fill = mo;
    fill.period = 1 << 30;
    fill.store_per_iteration = 0;  // all TN states
    MnemoPi filler(PolicyKind::kDiagGaussian, obs_dim, act, fill);
    Rng rng(3);
    for (std::int64_t i = 1; filler.memory_size() < m; ++i) {
      Rollout(ppo, env, 1000 + static_cast<std::uint64_t>(i) * 100, rng, buf);
      filler.PrepareRollout(ppo, buf, i);
      filler.Store();
    }
    env.set_update(false);
    std::stringstream a, b;
    ppo.Save(a);
    filler.Save(b);
    agent_blob = a.str();
    anchor_blob = b.str();
  }
  MnemoPi anchor(PolicyKind::kDiagGaussian, obs_dim, act, mo);

  const auto restore = [&] {
    std::istringstream a(agent_blob), b(anchor_blob);
    ppo.Load(a);
    anchor.Load(b);
  };
  // One PPO iteration from the snapshot, with or without the anchor; adds its wall time (whole,
  // PrepareRollout, Update, Store) and CPU time to `t`.
  struct Times {
    double wall = 0.0, cpu = 0.0, prepare = 0.0, update = 0.0, store = 0.0;
  } plain, with_mnemo;
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  const auto iteration = [&](MnemoPi* mnemo, Times& t) {
    state.PauseTiming();
    restore();
    state.ResumeTiming();
    Rng rng(11);
    const double c0 = ThreadCpuSecondsNow();
    const auto t0 = Clock::now();
    Rollout(ppo, env, 0, rng, buf);
    const auto t1 = Clock::now();
    if (mnemo != nullptr) mnemo->PrepareRollout(ppo, buf, 1);
    const auto t2 = Clock::now();
    ppo.Update(buf, rng, mnemo);
    const auto t3 = Clock::now();
    if (mnemo != nullptr) mnemo->Store();
    const auto t4 = Clock::now();
    t.cpu += ThreadCpuSecondsNow() - c0;
    t.wall += seconds(t0, t4);
    t.prepare += seconds(t1, t2);
    t.update += seconds(t2, t3);
    t.store += seconds(t3, t4);
  };
  long pairs = 0;
  for (auto _ : state) {
    iteration(nullptr, plain);
    iteration(&anchor, with_mnemo);
    benchmark::DoNotOptimize(anchor.last_stats().w2);
    if (!anchor.last_stats().active) state.SkipWithError("Mnemo-π was not active");
    ++pairs;
  }
  const double n = static_cast<double>(pairs), steps = n * static_cast<double>(buf.size());
  state.counters["ppo_ms"] = 1e3 * plain.wall / n;
  state.counters["mnemo_ms"] = 1e3 * with_mnemo.wall / n;
  state.counters["ppo_step_us"] = 1e6 * plain.wall / steps;
  state.counters["mnemo_step_us"] = 1e6 * with_mnemo.wall / steps;
  state.counters["overhead"] = with_mnemo.wall / plain.wall - 1.0;
  state.counters["overhead_cpu"] = with_mnemo.cpu / plain.cpu - 1.0;
  state.counters["prepare_ms"] = 1e3 * with_mnemo.prepare / n;
  state.counters["store_ms"] = 1e3 * with_mnemo.store / n;
  state.counters["ppo_update_ms"] = 1e3 * plain.update / n;
  state.counters["mnemo_update_ms"] = 1e3 * with_mnemo.update / n;
  state.counters["w2"] = anchor.last_stats().w2;
  state.counters["mem"] = anchor.last_stats().memory_size;
}
BENCHMARK(BM_PPOIterationMnemoPi)
    ->Name("PPOIterationMnemoPi")
    ->ArgName("M")
    ->Arg(1024)  // MnemoPiOptions::Default()'s M
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
