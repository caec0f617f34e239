// The MuJoCo learning checks at the reduced budget (100k steps), through the real training
// loop: TD3, with and without Mnemo-G, on InvertedPendulum-v4 and Hopper-v4 with CleanRL's
// settings except a 10k-step warm-up (CleanRL's 25k is a quarter of this budget). Each run takes
// minutes, so these live in `tests_agents_long` (label agents-long), which CI does not run:
//   ctest --preset long      or      build/tests/tests_agents_long
// A random policy scores ~5 on InvertedPendulum and ~18 on Hopper (the run prints it); we ask for a
// clear margin over it on every seed, and print the evaluation curve (eval.csv) for the notes.
// The statistic is the mean of the last three evaluations (80k, 90k, 100k steps; 10 episodes
// each): one evaluation of a Hopper policy still learning to balance swings by ±100.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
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

double RandomReturn(const TrainConfig& config) {
  return testing::UniformRandomPolicyReturn(config.env_id, config.eval_episodes, config.EvalSeed());
}

// Trains and returns (the mean of the last three evaluations, random return); prints eval.csv.
std::pair<double, double> Train100k(const std::string& env_id, bool mnemo, std::uint64_t seed) {
  TrainConfigRequest request;
  request.algo = Algo::kTd3;
  request.env_id = env_id;
  request.use_mnemo = mnemo;
  request.seed = seed;
  request.preset = "none";  // CleanRL's settings
  request.sets = {"train.total_steps=100000", "train.eval_every=10000",
                  "train.checkpoint_every=50000", "td3.learning_starts=10000"};
  const TrainConfig config = ResolveTrainConfig(request);
  TrainRunOptions run;
  run.out_dir = fs::path(::testing::TempDir()) /
                ("mnemo_long_" + env_id + (mnemo ? "_mnemo_" : "_") + std::to_string(seed));
  fs::remove_all(run.out_dir);
  const TrainSummary s = RunTraining(config, run);
  EXPECT_FALSE(s.diverged) << s.message;
  const double random = RandomReturn(config);
  std::printf("td3%s %s seed %d: %.1f ± %.1f after 100k steps (random %.1f; %.0f s)\n",
              mnemo ? "+Mnemo-G" : "", env_id.c_str(), static_cast<int>(seed),
              s.final_eval_mean.value_or(0.0), s.final_eval_std.value_or(0.0), random, s.seconds);
  std::ifstream eval(run.out_dir / "eval.csv");
  std::vector<double> means;  // mean_return, the second field of each row after the header
  for (std::string line; std::getline(eval, line);) {
    std::printf("  %s\n", line.c_str());
    const auto comma = line.find(',');
    if (comma != std::string::npos && line.compare(0, comma, "step") != 0)
      means.push_back(std::stod(line.substr(comma + 1)));
  }
  EXPECT_EQ(means.size(), 10u) << "evaluations every 10k steps";
  if (means.size() < 3) return {-1e9, random};
  const double last3 =
      (means[means.size() - 1] + means[means.size() - 2] + means[means.size() - 3]) / 3.0;
  EXPECT_NEAR(means.back(), s.final_eval_mean.value_or(-1e9),
              1e-6 * (1.0 + std::abs(means.back())));
  std::printf("  mean of the last three evaluations: %.1f\n", last3);
  return {last3, random};
}

TEST(LearningLong, Td3LearnsInvertedPendulum) {
  for (std::uint64_t seed : {0u, 1u}) {
    const auto [learned, random] = Train100k("InvertedPendulum-v4", false, seed);
    EXPECT_GT(learned, random + 100.0);
  }
}
TEST(LearningLong, Td3WithMnemoGLearnsInvertedPendulum) {
  for (std::uint64_t seed : {0u, 1u}) {
    const auto [learned, random] = Train100k("InvertedPendulum-v4", true, seed);
    EXPECT_GT(learned, random + 100.0);
  }
}
TEST(LearningLong, Td3LearnsHopper) {
  for (std::uint64_t seed : {0u, 1u}) {
    const auto [learned, random] = Train100k("Hopper-v4", false, seed);
    EXPECT_GT(learned, random + 200.0);
  }
}
TEST(LearningLong, Td3WithMnemoGLearnsHopper) {
  for (std::uint64_t seed : {0u, 1u}) {
    const auto [learned, random] = Train100k("Hopper-v4", true, seed);
    EXPECT_GT(learned, random + 200.0);
  }
}

}  // namespace
}  // namespace mnemo::agents
