// One PPO minibatch step (agents/ppo/ppo.h, PPO::MinibatchStep) on a fixed minibatch of 256
// samples of a diagonal-Gaussian policy:
//   PPOUpdate/hidden:64    Pendulum sizes: obs 3, act 1, actor and critic 64-64
//   PPOUpdate/hidden:256   Hopper sizes: obs 11, act 3, actor and critic 256-256
// A step is the actor's and the critic's forward pass, the log-probabilities and entropy, the
// clipped surrogate and the clipped value loss with their gradients, both backward passes, the
// global gradient-norm clip and the Adam steps on actor, log-std and critic. CleanRL's
// ppo_continuous_action.py settings otherwise (tanh, ε 0.2, clip_vloss, c_v 0.5, max_grad_norm
// 0.5, Adam lr 3e-4 ε 1e-5, per-minibatch advantage normalisation). The rollout (sampling, GAE)
// is not timed. The machine is shared: compare the medians of one run with
// --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true; the PyTorch peer is
// bench/pytorch_ppo_update.py (run interleaved by bench/run_ppo_comparison.sh). Also linked
// into mnemo_bench.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <numeric>
#include <vector>

#include "agents/ppo/ppo.h"
#include "core/rng.h"

namespace {

using mnemo::Rng;
using mnemo::agents::PolicyKind;
using mnemo::agents::PPO;
using mnemo::agents::PPOOptions;
using mnemo::agents::RolloutBuffer;

void BM_PPOUpdate(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0));
  const int obs = hidden == 256 ? 11 : 3;
  const int act = hidden == 256 ? 3 : 1;
  PPOOptions o = PPOOptions::CleanRLContinuous();
  o.num_envs = 1;
  o.num_steps = 256;
  o.num_minibatches = 1;
  o.actor_hidden = {hidden, hidden};
  o.critic_hidden = {hidden, hidden};
  Rng init(1), rng(2);
  PPO ppo(obs, act, PolicyKind::kDiagGaussian, o, init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  Eigen::MatrixXf s(obs, 1), a(act, 1), lp(1, 1), v(1, 1);
  for (int t = 0; t < o.num_steps; ++t) {
    for (int i = 0; i < obs; ++i) s(i, 0) = static_cast<float>(rng.Normal());
    ppo.Sample(s, rng, a, lp, v);
    buf.obs(t) = s;
    buf.actions(t) = a;
    buf.log_probs(t) = lp;
    buf.values(t) = v;
    buf.rewards(t)(0, 0) = static_cast<float>(rng.Normal());
  }
  ppo.Value(s, buf.last_values());
  buf.ComputeAdvantages(o.gamma, o.gae_lambda);
  buf.Shuffle(rng);
  const std::vector<int>& idx = buf.indices();
  for (auto _ : state) {
    const auto loss = ppo.MinibatchStep(buf, idx);
    benchmark::DoNotOptimize(loss.loss);
  }
  state.SetItemsProcessed(state.iterations() * o.num_steps);
}

// Registered as PPOUpdate/hidden:64 and PPOUpdate/hidden:256, the names the comparison with
// bench/pytorch_ppo_update.py uses.
const bool registered = [] {
  benchmark::RegisterBenchmark("PPOUpdate", BM_PPOUpdate)
      ->ArgName("hidden")
      ->Arg(64)
      ->Arg(256)
      ->Unit(benchmark::kMicrosecond);
  return true;
}();

}  // namespace
