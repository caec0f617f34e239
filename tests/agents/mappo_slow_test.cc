// Learning check through the real training loop (agents/train/mappo_trainer.h) with the shipped
// mpe/simple_spread preset, scaled down to fit CI: MAPPO and MAPPO + Mnemo-π (its default form)
// beat the uniform-random policy clearly on Spread. The random policy's average_episode_rewards
// (§B9's metric: the mean over copies of the 25-step summed shared reward) is measured here on 256
// seeded episodes; "clearly" = the mean of the last ten iterations' average_episode_rewards (320
// episodes of the stochastic policy) is at least 12 above it, and the final deterministic
// evaluation (32 episodes) beats it. The run: the preset's MAPPO on 32 copies instead of 128 (the
// authors' issue #46: fewer copies learn slower), 120 iterations = 96,000 env steps. The recurrent
// variant (rmappo, the `rmappo` preset's switch: GRU actor and critic, chunks of 10) on the same
// 32 copies for 80 iterations = 64,000 env steps, with the same two criteria.
// Label agents-slow (Release only).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "agents/train/config.h"
#include "agents/train/trainer.h"
#include "core/rng.h"
#include "envs/mpe/multi_agent_registry.h"

namespace mnemo::agents {
namespace {

namespace fs = std::filesystem;

constexpr int kMappoSlowCopies = 32;
constexpr int kMappoSlowIterations = 120;
constexpr int kRmappoSlowIterations = 80;

// average_episode_rewards of uniform-random actions: `copies` episodes of mpe/simple_spread with
// seeds 1000 + e, the mean over episodes of Σ_t (mean over agents of r_t).
double MappoRandomPolicyAverageEpisodeRewards(int copies) {
  std::unique_ptr<envs::MultiAgentEnv> env = envs::MakeMultiAgent("mpe/simple_spread");
  Rng rng(2024);
  const int n = env->num_agents();
  std::vector<Eigen::VectorXd> actions(static_cast<std::size_t>(n), Eigen::VectorXd::Zero(1));
  double total = 0.0;
  for (int e = 0; e < copies; ++e) {
    env->Reset(1000 + static_cast<std::uint64_t>(e));
    for (;;) {
      for (auto& a : actions) a[0] = static_cast<double>(rng.Below(5));
      const envs::MultiAgentStepResult r = env->Step(actions);
      total += r.rewards.mean();
      if (r.done()) break;
    }
  }
  return total / copies;
}

// The mean of column `column` over the last `last` rows of a CSV file.
double MappoMeanOfLastRows(const fs::path& csv, int column, int last) {
  std::ifstream in(csv);
  std::vector<double> values;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string f;
    for (int c = 0; c <= column; ++c) std::getline(l, f, ',');
    values.push_back(std::stod(f));
  }
  EXPECT_GE(static_cast<int>(values.size()), last);
  double s = 0.0;
  for (std::size_t i = values.size() - last; i < values.size(); ++i) s += values[i];
  return s / last;
}

void ExpectMappoBeatsRandom(bool mnemo, double random, bool recurrent = false) {
  const int iterations = recurrent ? kRmappoSlowIterations : kMappoSlowIterations;
  TrainConfigRequest request;
  request.algo = Algo::kMappo;
  request.env_id = "mpe/simple_spread";
  request.use_mnemo = mnemo;
  request.seed = 1;
  request.total_steps = 25 * kMappoSlowCopies * iterations;  // 96,000 (rmappo 64,000) env steps
  request.sets = {"mappo.n_rollout_threads=" + std::to_string(kMappoSlowCopies),
                  "train.eval_every=0", "train.eval_episodes=32", "train.checkpoint_every=0",
                  recurrent ? "mappo.recurrent=true" : "mappo.recurrent=false"};
  const TrainConfig config = ResolveTrainConfig(request);
  TrainRunOptions run;
  run.out_dir =
      fs::path(::testing::TempDir()) / (std::string("mnemo_mappo_learning") +
                                        (mnemo ? "_mnemo" : "") + (recurrent ? "_recurrent" : ""));
  fs::remove_all(run.out_dir);
  const TrainSummary s = RunTraining(config, run);
  ASSERT_FALSE(s.diverged) << s.message;
  const double first = MappoMeanOfLastRows(run.out_dir / "progress.csv", 3, iterations);
  const double last = MappoMeanOfLastRows(run.out_dir / "progress.csv", 3, 10);
  std::printf(
      "%smappo%s on mpe/simple_spread: average_episode_rewards %.1f over the run, %.1f over "
      "the last 10 iterations; final evaluation %.1f ± %.1f; random policy %.1f (%.1f s)\n",
      recurrent ? "r" : "", mnemo ? "+Mnemo-pi" : "", first, last, s.final_eval_mean.value_or(0.0),
      s.final_eval_std.value_or(0.0), random, s.seconds);
  EXPECT_GT(last, random + 12.0);
  ASSERT_TRUE(s.final_eval_mean.has_value());
  EXPECT_GT(*s.final_eval_mean, random);
  fs::remove_all(run.out_dir);
}

TEST(MappoLearning, MappoAndMappoWithMnemoPiBeatTheRandomPolicyOnSpread) {
  const double random = MappoRandomPolicyAverageEpisodeRewards(256);
  EXPECT_LE(random, -75.0);  // §B12's bound holds for any policy
  ExpectMappoBeatsRandom(false, random);
  ExpectMappoBeatsRandom(true, random);
}

TEST(MappoLearning, RecurrentMappoBeatsTheRandomPolicyOnSpread) {
  const double random = MappoRandomPolicyAverageEpisodeRewards(256);
  ExpectMappoBeatsRandom(false, random, true);
}

}  // namespace
}  // namespace mnemo::agents
