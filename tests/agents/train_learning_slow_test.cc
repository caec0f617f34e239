// Learning checks through the real training loop (agents/train/trainer.h), with the shipped
// presets: DDPG and TD3, each with and without Mnemo-G (its default form), learn Pendulum-v1 in
// 20,000 steps. "Learns" = the final deterministic evaluation (10 episodes, the run's eval seeds)
// beats a uniform-random policy on the same episodes by a wide margin and reaches the band the
// issue asks for TD3 (about −150 to −250; we require better than −400 for every run so that one
// unlucky seed does not hide a broken agent, and better than −300 on average).
// Label agents-slow (CI runs it in the Release build only). The MuJoCo checks are in
// train_learning_long_test.cc (by hand).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "agents/train/config.h"
#include "agents/train/trainer.h"
#include "core/rng.h"
#include "envs/registry.h"
#include "tests/agents/learning_loop.h"

namespace mnemo::agents {
namespace {

namespace fs = std::filesystem;

// The mean return of uniform-random actions on the evaluation episodes of `config`.
double RandomPolicyReturn(const TrainConfig& config) {
  return testing::UniformRandomPolicyReturn(config.env_id, config.eval_episodes, config.EvalSeed());
}

struct Outcome {
  double final_return = 0.0;
  double random_return = 0.0;
};

// Trains env_id with its shipped preset plus `sets`; returns the final evaluation and the
// random policy's return on the same episodes.
Outcome Train(Algo algo,
              bool mnemo,
              const std::string& env_id,
              std::uint64_t seed,
              const std::vector<std::string>& sets = {}) {
  TrainConfigRequest request;
  request.algo = algo;
  request.env_id = env_id;
  request.use_mnemo = mnemo;
  request.seed = seed;
  request.sets = sets;
  const TrainConfig config = ResolveTrainConfig(request);
  TrainRunOptions run;
  run.out_dir = fs::path(::testing::TempDir()) /
                ("mnemo_learning_" + env_id + "_" + std::string(ToString(algo)) +
                 (mnemo ? "_mnemo_" : "_") + std::to_string(seed));
  fs::remove_all(run.out_dir);
  const TrainSummary s = RunTraining(config, run);
  EXPECT_FALSE(s.diverged) << s.message;
  EXPECT_TRUE(s.final_eval_mean.has_value());
  const Outcome o{s.final_eval_mean.value_or(-1e9), RandomPolicyReturn(config)};
  std::printf("%s%s %s seed %d: %.1f ± %.1f after %lld steps (random policy %.1f; %.1f s)\n",
              ToString(algo), mnemo ? "+Mnemo-G" : "", env_id.c_str(), static_cast<int>(seed),
              o.final_return, s.final_eval_std.value_or(0.0),
              static_cast<long long>(config.total_steps), o.random_return, s.seconds);
  return o;
}

double TrainPendulum(Algo algo, bool mnemo, std::uint64_t seed) {
  const Outcome o = Train(algo, mnemo, "Pendulum-v1", seed);
  EXPECT_GT(o.final_return, o.random_return + 500.0);
  EXPECT_GT(o.final_return, -400.0);
  return o.final_return;
}

void ExpectLearnsPendulum(Algo algo, bool mnemo) {
  double sum = 0.0;
  for (std::uint64_t seed : {0u, 1u}) sum += TrainPendulum(algo, mnemo, seed);
  EXPECT_GT(sum / 2.0, -300.0);
}

TEST(LearningThroughTrainer, Td3LearnsPendulum) {
  ExpectLearnsPendulum(Algo::kTd3, false);
}
TEST(LearningThroughTrainer, Td3WithMnemoGLearnsPendulum) {
  ExpectLearnsPendulum(Algo::kTd3, true);
}
TEST(LearningThroughTrainer, DdpgLearnsPendulum) {
  ExpectLearnsPendulum(Algo::kDdpg, false);
}
TEST(LearningThroughTrainer, DdpgWithMnemoGLearnsPendulum) {
  ExpectLearnsPendulum(Algo::kDdpg, true);
}

// The short form of the InvertedPendulum-v4 check (the 100k-step one is in
// train_learning_long_test.cc): 20k steps with 64-64 networks, lr 1e-3 and 1,000 warm-up steps.
// A random policy balances for ~5–10 steps; we ask for three times the random return and at
// least 20 more, on the mean of two seeds.
void ExpectLearnsInvertedPendulumShort(bool mnemo) {
  const std::vector<std::string> sets = {"train.total_steps=20000",
                                         "train.eval_episodes=5",
                                         "td3.actor_hidden=[64,64]",
                                         "td3.critic_hidden=[64,64]",
                                         "td3.learning_starts=1000",
                                         "td3.actor_optimizer.learning_rate=1e-3",
                                         "td3.critic_optimizer.learning_rate=1e-3"};
  double learned = 0.0, random = 0.0;
  for (std::uint64_t seed : {0u, 1u}) {
    const Outcome o = Train(Algo::kTd3, mnemo, "InvertedPendulum-v4", seed, sets);
    learned += o.final_return / 2.0;
    random += o.random_return / 2.0;
  }
  EXPECT_GT(learned, 3.0 * random);
  EXPECT_GT(learned, random + 20.0);
}

TEST(LearningThroughTrainer, Td3LearnsInvertedPendulumShort) {
  ExpectLearnsInvertedPendulumShort(false);
}
TEST(LearningThroughTrainer, Td3WithMnemoGLearnsInvertedPendulumShort) {
  ExpectLearnsInvertedPendulumShort(true);
}

// ---- PPO through the on-policy loop (agents/train/on_policy_trainer.h)
// --------------------------- The random baseline of a discrete task: uniform actions
// (Rng(12345).Below(n)) on the run's evaluation episodes.
double RandomDiscretePolicyReturn(const TrainConfig& config) {
  std::unique_ptr<envs::Env> env = envs::Make(config.env_id);
  Rng rng(12345);
  const int n = env->action_space().n();
  return testing::MeanEpisodeReturn(*env, config.eval_episodes, config.EvalSeed(),
                                    [&](const Eigen::VectorXd&, Eigen::VectorXd& a) {
                                      a[0] = static_cast<double>(rng.Below(n));
                                    });
}

Outcome TrainPpo(bool mnemo,
                 const std::string& env_id,
                 std::uint64_t seed,
                 const std::vector<std::string>& sets = {},
                 const std::string& preset = "") {
  TrainConfigRequest request;
  request.algo = Algo::kPpo;
  request.env_id = env_id;
  request.use_mnemo = mnemo;
  request.seed = seed;
  request.sets = sets;
  request.preset = preset;
  const TrainConfig config = ResolveTrainConfig(request);
  TrainRunOptions run;
  run.out_dir = fs::path(::testing::TempDir()) /
                ("mnemo_learning_ppo_" + env_id + (mnemo ? "_mnemo_" : "_") + std::to_string(seed));
  fs::remove_all(run.out_dir);
  const TrainSummary s = RunTraining(config, run);
  EXPECT_FALSE(s.diverged) << s.message;
  EXPECT_TRUE(s.final_eval_mean.has_value());
  const bool discrete = envs::Make(env_id)->action_space().is_discrete();
  const Outcome o{s.final_eval_mean.value_or(-1e9),
                  discrete ? RandomDiscretePolicyReturn(config) : RandomPolicyReturn(config)};
  std::printf("ppo%s %s seed %d: %.1f ± %.1f after %lld steps (random policy %.1f; %.1f s)\n",
              mnemo ? "+Mnemo-pi" : "", env_id.c_str(), static_cast<int>(seed), o.final_return,
              s.final_eval_std.value_or(0.0), static_cast<long long>(s.steps), o.random_return,
              s.seconds);
  return o;
}

// The CartPole check at its full budget: >= 400 mean evaluation return within 100k
// steps (CleanRL ppo.py's settings, the shipped preset; 195 iterations, ~1 s). A random policy
// scores ~20.
void ExpectPpoLearnsCartPole(bool mnemo) {
  const Outcome o = TrainPpo(mnemo, "CartPole-v1", 1, {"train.total_steps=100000"});
  EXPECT_GE(o.final_return, 400.0);
  EXPECT_GT(o.final_return, o.random_return + 300.0);
}
TEST(LearningThroughTrainer, PpoLearnsCartPoleIn100kSteps) {
  ExpectPpoLearnsCartPole(false);
}
TEST(LearningThroughTrainer, PpoWithMnemoPiLearnsCartPoleIn100kSteps) {
  ExpectPpoLearnsCartPole(true);
}

// Pendulum-v1 with RLtools' settings (the shipped rltools-pendulum preset, 307,200 steps) but 50
// evaluation episodes instead of 1000 to keep it short: RLtools reaches about -178 (§4c); a random
// policy about -1200. We ask for better than -400 and 500 above random.
void ExpectPpoLearnsPendulum(bool mnemo) {
  const Outcome o =
      TrainPpo(mnemo, "Pendulum-v1", 0, {"train.eval_episodes=50"}, "rltools-pendulum");
  EXPECT_GT(o.final_return, -400.0);
  EXPECT_GT(o.final_return, o.random_return + 500.0);
}
TEST(LearningThroughTrainer, PpoLearnsPendulumWithRLtoolsSettings) {
  ExpectPpoLearnsPendulum(false);
}
TEST(LearningThroughTrainer, PpoWithMnemoPiLearnsPendulumWithRLtoolsSettings) {
  ExpectPpoLearnsPendulum(true);
}

// The short form of the InvertedPendulum-v4 check (>= 800 within 150k steps; the shipped
// preset runs 153,600): CleanRL's continuous defaults for 40,960 steps (20 iterations). A random
// policy balances for ~5-10 steps.
void ExpectPpoLearnsInvertedPendulumShort(bool mnemo) {
  const Outcome o =
      TrainPpo(mnemo, "InvertedPendulum-v4", 0, {"train.total_steps=40960", "train.eval_every=0"});
  EXPECT_GE(o.final_return, 800.0);
  EXPECT_GT(o.final_return, 10.0 * o.random_return);
}
TEST(LearningThroughTrainer, PpoLearnsInvertedPendulumShort) {
  ExpectPpoLearnsInvertedPendulumShort(false);
}
TEST(LearningThroughTrainer, PpoWithMnemoPiLearnsInvertedPendulumShort) {
  ExpectPpoLearnsInvertedPendulumShort(true);
}

}  // namespace
}  // namespace mnemo::agents
