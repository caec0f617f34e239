// Learning checks of discrete PPO with the MinAtar conv torso (ppo.network minatar_conv, the
// shipped MinAtar/<Game>-v1 presets: PPOOptions::GymnaxMinAtar()) through the real training loop,
// with and without Mnemo-π, on Breakout and Space Invaders, at a short fixed budget (fixed seeds).
// "Learns" = the final evaluation (the run's 20 deterministic episodes) clearly beats a uniform-
// random policy on the same episodes; the margins are stated at each check. Label agents-slow
// (CI runs it in the Release build only).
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

struct MinAtarOutcome {
  double final_return = 0.0;
  double random_return = 0.0;
};

// Uniform actions (Rng(12345).Below(n)) on the run's evaluation episodes.
double MinAtarRandomPolicyReturn(const TrainConfig& config) {
  std::unique_ptr<envs::Env> env = envs::Make(config.env_id);
  Rng rng(12345);
  const int n = env->action_space().n();
  return testing::MeanEpisodeReturn(*env, config.eval_episodes, config.EvalSeed(),
                                    [&](const Eigen::VectorXd&, Eigen::VectorXd& a) {
                                      a[0] = static_cast<double>(rng.Below(n));
                                    });
}

MinAtarOutcome TrainPpoOnMinAtar(const std::string& env_id, bool mnemo, long long steps) {
  TrainConfigRequest request;
  request.algo = Algo::kPpo;
  request.env_id = env_id;
  request.use_mnemo = mnemo;
  request.seed = 1;
  request.sets = {"train.total_steps=" + std::to_string(steps), "train.eval_every=0",
                  "train.eval_episodes=20", "train.checkpoint_every=0"};
  const TrainConfig config = ResolveTrainConfig(request);
  EXPECT_EQ(config.ppo.network, PpoNetwork::kMinAtarConv);  // the shipped preset's torso
  EXPECT_EQ(config.normalize_observation, std::optional<bool>(false));
  TrainRunOptions run;
  run.out_dir = fs::path(::testing::TempDir()) /
                ("mnemo_ppo_minatar_" + env_id.substr(8) + (mnemo ? "_mnemo" : ""));
  fs::remove_all(run.out_dir);
  const TrainSummary s = RunTraining(config, run);
  EXPECT_FALSE(s.diverged) << s.message;
  EXPECT_TRUE(s.final_eval_mean.has_value());
  const MinAtarOutcome o{s.final_eval_mean.value_or(-1e9), MinAtarRandomPolicyReturn(config)};
  std::printf("ppo%s %s: %.2f ± %.2f after %lld steps (random policy %.2f; %.1f s)\n",
              mnemo ? "+Mnemo-pi" : "", env_id.c_str(), o.final_return,
              s.final_eval_std.value_or(0.0), static_cast<long long>(s.steps), o.random_return,
              s.seconds);
  fs::remove_all(run.out_dir);
  return o;
}

}  // namespace
}  // namespace mnemo::agents

namespace mnemo::agents {
namespace {

// 50 iterations of 8 envs × 128 steps: about 40 s of one core for the four runs (Release; PPO
// ~0.13 s per iteration, Mnemo-π about doubles it). Measured with these seeds (20 episodes):
// Breakout 5.0 (PPO) and 4.7 (Mnemo-π), Space Invaders 12.8 and 7.0.
constexpr long long kMinAtarSteps = 51200;

// Breakout: a uniform-random policy scores 0.52 ± 0.02 per episode (shared/specs/minatar.md §7,
// 1000 episodes, full action set; no random episode there scored more than 5), ~0.3 on these 20.
// We ask for 2 points above it: seven times the random mean.
void ExpectPpoLearnsMinAtarBreakout(bool mnemo) {
  const MinAtarOutcome o = TrainPpoOnMinAtar("MinAtar/Breakout-v1", mnemo, kMinAtarSteps);
  EXPECT_GT(o.final_return, o.random_return + 2.0);
}
TEST(PpoMinAtarLearning, BreakoutBeatsRandomBy2) {
  ExpectPpoLearnsMinAtarBreakout(false);
}
TEST(PpoMinAtarLearning, BreakoutWithMnemoPiBeatsRandomBy2) {
  ExpectPpoLearnsMinAtarBreakout(true);
}

// Space Invaders: random 2.84 ± 0.08 (§7, full set; per-episode std ≈ 2.4), ~3.6 on these 20 with
// the minimal set. 2 points above it is about four standard errors of a 20-episode random mean.
void ExpectPpoLearnsMinAtarSpaceInvaders(bool mnemo) {
  const MinAtarOutcome o = TrainPpoOnMinAtar("MinAtar/SpaceInvaders-v1", mnemo, kMinAtarSteps);
  EXPECT_GT(o.final_return, o.random_return + 2.0);
}
TEST(PpoMinAtarLearning, SpaceInvadersBeatsRandomBy2) {
  ExpectPpoLearnsMinAtarSpaceInvaders(false);
}
TEST(PpoMinAtarLearning, SpaceInvadersWithMnemoPiBeatsRandomBy2) {
  ExpectPpoLearnsMinAtarSpaceInvaders(true);
}

}  // namespace
}  // namespace mnemo::agents
