// A minimal off-policy training loop for the learning checks (the real loop is agents/train's),
// for any agent with DDPG/TD3's calls (RandomAction, Explore, Act, Update): uniform random actions
// for learning_starts steps, then exploration noise; each env step is stored (s' the true final
// observation; only `terminated` is stored, so truncation bootstraps) and, after the warm-up,
// followed by one update on a uniform minibatch. Every eval_every steps: eval_episodes
// deterministic episodes on a separate env instance with fixed seeds.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "core/rng.h"
#include "envs/env.h"
#include "envs/registry.h"

namespace mnemo::testing {

// Mean return of `episodes` episodes with seeds first_seed, first_seed + 1, …; policy(obs, action).
template <class Policy>
double MeanEpisodeReturn(envs::Env& env, int episodes, std::uint64_t first_seed, Policy&& policy) {
  Eigen::VectorXd action(env.action_space().dim());
  double total = 0.0;
  for (int e = 0; e < episodes; ++e) {
    Eigen::VectorXd obs = env.Reset(first_seed + static_cast<std::uint64_t>(e));
    for (;;) {
      policy(obs, action);
      envs::StepResult r = env.Step(action);
      total += r.reward;
      if (r.terminated || r.truncated) break;
      obs = std::move(r.observation);
    }
  }
  return total / episodes;
}

// The mean return of uniform-random actions over `episodes` episodes with seeds first_seed, … (the
// baseline a learning check must beat), drawn from Rng(12345).
inline double UniformRandomPolicyReturn(const std::string& env_id,
                                        int episodes,
                                        std::uint64_t first_seed) {
  std::unique_ptr<envs::Env> env = envs::Make(env_id);
  Rng rng(12345);
  const Eigen::VectorXd low = env->action_space().low(), high = env->action_space().high();
  return MeanEpisodeReturn(*env, episodes, first_seed,
                           [&](const Eigen::VectorXd&, Eigen::VectorXd& a) {
                             for (Eigen::Index j = 0; j < a.size(); ++j)
                               a[j] = rng.Uniform(low[j], high[j]);
                           });
}

struct LearningCurve {
  double random_return = 0.0;  // the uniform-random policy on the evaluation episodes
  std::vector<std::pair<int, double>> evals;  // (step, mean deterministic return)
  double seconds = 0.0;                       // training wall time, evaluations included
  double final_return() const { return evals.empty() ? 0.0 : evals.back().second; }
};

struct LoopSettings {
  std::string env_id;
  int steps = 20'000;
  std::int64_t learning_starts = 100;
  std::int64_t buffer_size = 10'000;
  int batch_size = 100;
  int eval_every = 2'000;
  int eval_episodes = 5;
  std::uint64_t seed = 0;
  std::uint64_t eval_seed = 1'000'000;
};

// `make_agent(obs_dim, low, high, init_rng)` builds the agent.
template <class MakeAgent>
LearningCurve TrainAndEvaluate(const LoopSettings& s, MakeAgent&& make_agent, const char* label) {
  std::unique_ptr<envs::Env> env = envs::Make(s.env_id);
  std::unique_ptr<envs::Env> eval_env = envs::Make(s.env_id);
  const int obs_dim = env->observation_space().dim();
  const int act_dim = env->action_space().dim();
  Rng init(s.seed), rng(s.seed + 1), random_policy_rng(s.seed + 2);
  auto agent = make_agent(obs_dim, env->action_space().low(), env->action_space().high(), init);
  agents::ReplayBuffer buffer(obs_dim, act_dim, s.buffer_size);
  agents::ReplayBatch batch(obs_dim, act_dim, s.batch_size);

  LearningCurve curve;
  curve.random_return = MeanEpisodeReturn(*eval_env, s.eval_episodes, s.eval_seed,
                                          [&](const Eigen::VectorXd&, Eigen::VectorXd& a) {
                                            agent.RandomAction(random_policy_rng, a);
                                          });
  std::printf("%s %s seed %d: random policy %.1f per episode over %d episodes\n", label,
              s.env_id.c_str(), static_cast<int>(s.seed), curve.random_return, s.eval_episodes);
  const auto start = std::chrono::steady_clock::now();
  Eigen::VectorXd obs = env->Reset(s.seed), action(act_dim);
  for (int step = 1; step <= s.steps; ++step) {
    if (step <= s.learning_starts)
      agent.RandomAction(rng, action);
    else
      agent.Explore(obs, rng, action);
    envs::StepResult r = env->Step(action);
    buffer.Add(obs, action, r);
    obs = (r.terminated || r.truncated) ? env->Reset() : std::move(r.observation);
    if (step > s.learning_starts) {
      buffer.Sample(rng, batch);
      agent.Update(batch, rng);
    }
    if (step % s.eval_every == 0) {
      const double ret =
          MeanEpisodeReturn(*eval_env, s.eval_episodes, s.eval_seed,
                            [&](const Eigen::VectorXd& o, Eigen::VectorXd& a) { agent.Act(o, a); });
      curve.evals.emplace_back(step, ret);
      curve.seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("  step %6d  eval %8.1f  (%.1f s)\n", step, ret, curve.seconds);
    }
  }
  return curve;
}

}  // namespace mnemo::testing
