// The PPO side of the training config (agents/train/config.h, ppo_config_keys.h) and its shipped
// presets (agents/train/presets/ppo.yaml): keys round-trip, the rltools-pendulum preset is the
// setting of shared/anchors/rl-benchmarks.md §4c, every entry resolves, and the action-space rules
// (PPO takes discrete envs, DDPG/TD3 do not); and short runs of the on-policy loop
// (agents/train/on_policy_trainer.h) checked against its specification.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "agents/ppo/ppo.h"
#include "agents/train/config.h"
#include "agents/train/trainer.h"
#include "core/errors.h"
#include "tests/agents/scratch_dir.h"

namespace mnemo::agents {
namespace {

TrainConfig Resolve(const std::string& env,
                    const std::string& preset = "",
                    std::vector<std::string> sets = {}) {
  TrainConfigRequest r;
  r.algo = Algo::kPpo;
  r.env_id = env;
  r.preset = preset;
  r.sets = std::move(sets);
  return ResolveTrainConfig(r);
}

TEST(TrainPpoConfig, EveryPpoKeyRoundTripsThroughTheDump) {
  // Change every ppo.* value away from its default, dump, load the dump: the same config.
  TrainConfig c = Resolve("Pendulum-v1", "none",
                          {"ppo.num_envs=3",
                           "ppo.num_steps=100",
                           "ppo.num_minibatches=6",
                           "ppo.gamma=0.95",
                           "ppo.gae_lambda=0.9",
                           "ppo.update_epochs=3",
                           "ppo.clip_coef=0.1",
                           "ppo.clip_vloss=false",
                           "ppo.vf_coef=0.7",
                           "ppo.ent_coef=0.02",
                           "ppo.max_grad_norm=1.5",
                           "ppo.optimizer.learning_rate=1e-3",
                           "ppo.optimizer.beta1=0.8",
                           "ppo.optimizer.beta2=0.99",
                           "ppo.optimizer.eps=1e-7",
                           "ppo.anneal_lr=false",
                           "ppo.target_kl=0.015",
                           "ppo.norm_adv=false",
                           "ppo.actor_hidden=[16,8]",
                           "ppo.critic_hidden=[32]",
                           "ppo.activation=relu",
                           "ppo.mean_head=tanh",
                           "ppo.initial_std=0.5",
                           "ppo.hidden_gain=1.0",
                           "ppo.actor_output_gain=0.1",
                           "ppo.critic_output_gain=0.5",
                           "train.num_threads=2",
                           "train.normalize_observation=false",
                           "train.normalize_reward=true",
                           "train.clip_observation=5",
                           "train.clip_reward=3"});
  EXPECT_EQ(c.ppo.num_envs, 3);
  EXPECT_EQ(c.ppo.target_kl, 0.015);
  EXPECT_EQ(c.ppo.actor_hidden, (std::vector<int>{16, 8}));
  EXPECT_EQ(c.normalize_observation, false);
  const std::string dump = ToYaml(c);
  EXPECT_EQ(dump.find("td3:"), std::string::npos) << "a PPO dump holds no td3 section";
  EXPECT_EQ(dump.find("\nmnemo:"), std::string::npos) << "nor Mnemo-G's";
  TrainConfig back;
  LoadYamlInto(back, YAML::Load(dump), "dump");
  EXPECT_EQ(ToYaml(back), dump);
  EXPECT_EQ(back.ppo.optimizer.eps, 1e-7);
  EXPECT_EQ(back.ppo.mean_head, nn::OutputHead::kTanh);
}

TEST(TrainPpoConfig, OffPolicyDumpsHoldNoPpoKeys) {
  TrainConfigRequest r;
  r.algo = Algo::kTd3;
  r.env_id = "Pendulum-v1";
  const std::string dump = ToYaml(ResolveTrainConfig(r));
  EXPECT_EQ(dump.find("ppo"), std::string::npos);
  EXPECT_EQ(dump.find("num_threads"), std::string::npos);
}

// Every value against §4c of the anchors: 4 envs x 1024 steps, 75 iterations = 307,200 steps,
// minibatch 256, 2 epochs, Adam lr 1e-3 constant with eps 1e-8, no grad clipping, 64-64 ReLU,
// initial std 2.0, gamma 0.9, lambda 0.95, clip 0.2, no value clipping, entropy 0, value loss
// 0.5 MSE, advantages normalised, observation normalisation off, 1000 final evaluation episodes.
TEST(TrainPpoConfig, RLtoolsPendulumPresetIsTheAnchorsSetting) {
  const TrainConfig c = Resolve("Pendulum-v1", "rltools-pendulum");
  EXPECT_EQ(c.ppo.num_envs, 4);
  EXPECT_EQ(c.ppo.num_steps, 1024);
  EXPECT_EQ(c.total_steps, 307'200);
  EXPECT_EQ(c.total_steps / c.ppo.batch_size(), 75);
  EXPECT_EQ(c.ppo.minibatch_size(), 256);
  EXPECT_EQ(c.ppo.update_epochs, 2);
  EXPECT_EQ(c.ppo.optimizer.learning_rate, 1e-3);
  EXPECT_EQ(c.ppo.optimizer.eps, 1e-8);
  EXPECT_FALSE(c.ppo.anneal_lr);
  EXPECT_EQ(c.ppo.max_grad_norm, 0.0);
  EXPECT_EQ(c.ppo.actor_hidden, (std::vector<int>{64, 64}));
  EXPECT_EQ(c.ppo.critic_hidden, (std::vector<int>{64, 64}));
  EXPECT_EQ(c.ppo.activation, nn::Activation::kRelu);
  EXPECT_EQ(c.ppo.initial_std, 2.0);
  EXPECT_EQ(c.ppo.gamma, 0.9);
  EXPECT_EQ(c.ppo.gae_lambda, 0.95);
  EXPECT_EQ(c.ppo.clip_coef, 0.2);
  EXPECT_FALSE(c.ppo.clip_vloss);
  EXPECT_EQ(c.ppo.ent_coef, 0.0);
  EXPECT_EQ(c.ppo.vf_coef, 1.0);  // with L_v's own 1/2: 0.5 MSE
  EXPECT_TRUE(c.ppo.norm_adv);
  EXPECT_EQ(c.normalize_observation, false);
  EXPECT_EQ(c.normalize_reward, false);
  EXPECT_EQ(c.eval_episodes, 1000);
  EXPECT_EQ(c.eval_every, 0);
}

TEST(TrainPpoConfig, EveryShippedEntryResolves) {
  for (const PresetEntry& e : LoadPresetFile(Algo::kPpo, PresetFile(Algo::kPpo))) {
    SCOPED_TRACE(e.name);
    const std::string env = e.name == "rltools-pendulum" ? "Pendulum-v1" : e.name;
    EXPECT_FALSE(e.provenance.empty());
    EXPECT_NO_THROW(Resolve(env, e.name));
  }
  EXPECT_EQ(Resolve("CartPole-v1").ppo_preset, "cleanrl_discrete");
}

TEST(TrainPpoConfig, PpoTakesDiscreteEnvsOffPolicyAlgorithmsDoNot) {
  EXPECT_NO_THROW(Resolve("CartPole-v1"));
  for (Algo algo : {Algo::kTd3, Algo::kDdpg}) {
    TrainConfigRequest r;
    r.algo = algo;
    r.env_id = "CartPole-v1";
    try {
      ResolveTrainConfig(r);
      ADD_FAILURE() << ToString(algo) << " accepted CartPole-v1";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("Discrete"), std::string::npos) << e.what();
    }
  }
}

TEST(TrainPpoConfig, BadValuesNameTheKeyAndTheValue) {
  auto message = [](std::vector<std::string> sets) {
    try {
      Resolve("Pendulum-v1", "none", std::move(sets));
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string m = message({"ppo.num_minibatches=7"});  // 2048 columns
  EXPECT_NE(m.find("ppo.num_minibatches"), std::string::npos) << m;
  EXPECT_NE(m.find("7"), std::string::npos) << m;
  EXPECT_NE(message({"train.clip_reward=0"}).find("train.clip_reward"), std::string::npos);
  EXPECT_NE(message({"train.normalize_reward=maybe"}).find("maybe"), std::string::npos);
  EXPECT_NE(message({"ppo.preset=zoo"}).find("zoo"), std::string::npos);
  EXPECT_NE(message({"train.total_steps=1000"}).find("train.total_steps"), std::string::npos);
}

// The rows of a CSV file (header dropped), split on commas.
std::vector<std::vector<std::string>> CsvRows(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

TrainSummary RunPpo(const std::filesystem::path& out,
                    std::vector<std::string> sets,
                    const std::string& env = "CartPole-v1",
                    std::int64_t steps = 4096) {
  TrainConfigRequest r;
  r.algo = Algo::kPpo;
  r.env_id = env;
  r.total_steps = steps;
  r.seed = 5;
  r.preset = "none";
  r.sets = std::move(sets);
  TrainRunOptions run;
  run.out_dir = out;
  return RunTraining(ResolveTrainConfig(r), run);
}

// episodes.csv holds the RAW env returns even when the loop normalises the rewards it learns
// from: CartPole pays exactly 1 per step, so every return equals its length.
TEST(TrainPpoLoop, EpisodeReturnsAreTheRawRewardsUnderRewardNormalisation) {
  testing::ScratchDir dir("ppo_raw_returns");
  const TrainSummary s =
      RunPpo(dir.path() / "run", {"train.normalize_reward=true", "train.normalize_observation=true",
                                  "ppo.num_envs=4", "ppo.num_steps=128"});
  ASSERT_FALSE(s.diverged) << s.message;
  const auto rows = CsvRows(dir.path() / "run" / "episodes.csv");
  ASSERT_GT(rows.size(), 20u);
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 5u);
    EXPECT_EQ(std::stod(row[2]), std::stod(row[3])) << "return vs length";
  }
  EXPECT_EQ(static_cast<std::int64_t>(rows.size()), s.episodes);
}

// One progress row per iteration, K = total_steps / (T N) = 8, at steps k T N, with CleanRL's
// annealed rate lr0 (1 − (k − 1)/K) when ppo.anneal_lr, and lr0 throughout when not.
TEST(TrainPpoLoop, ProgressHasOneRowPerIterationWithTheAnnealedRate) {
  testing::ScratchDir dir("ppo_anneal");
  for (bool anneal : {true, false}) {
    const std::filesystem::path out = dir.path() / (anneal ? "anneal" : "constant");
    const TrainSummary s =
        RunPpo(out, {"ppo.num_envs=2", "ppo.num_steps=256", "ppo.num_minibatches=4",
                     "ppo.optimizer.learning_rate=0.002",
                     std::string("ppo.anneal_lr=") + (anneal ? "true" : "false")});
    ASSERT_FALSE(s.diverged) << s.message;
    EXPECT_EQ(s.steps, 4096);
    const auto rows = CsvRows(out / "progress.csv");
    ASSERT_EQ(rows.size(), 8u);
    for (int k = 1; k <= 8; ++k) {
      EXPECT_EQ(std::stoll(rows[k - 1][0]), 512 * k);
      EXPECT_EQ(std::stoll(rows[k - 1][1]), k);
      const double expected = anneal ? 0.002 * (1.0 - (k - 1) / 8.0) : 0.002;
      EXPECT_NEAR(std::stod(rows[k - 1][6]), expected, 1e-15) << "iteration " << k;
    }
    // an evaluation at the end (eval_every 5000 > 4096: only the final one)
    const auto evals = CsvRows(out / "eval.csv");
    ASSERT_EQ(evals.size(), 1u);
    EXPECT_EQ(evals[0][0], "4096");
  }
}

// A run that is not a whole number of iterations stops after the last whole one (CleanRL's
// num_iterations = total_timesteps // batch_size).
TEST(TrainPpoLoop, RunsWholeIterationsOnly) {
  testing::ScratchDir dir("ppo_whole");
  const TrainSummary s =
      RunPpo(dir.path() / "run", {"ppo.num_envs=2", "ppo.num_steps=256", "ppo.num_minibatches=4"},
             "CartPole-v1", 1500);
  EXPECT_EQ(s.steps, 1024);
  EXPECT_EQ(CsvRows(dir.path() / "run" / "progress.csv").size(), 2u);
}

}  // namespace
}  // namespace mnemo::agents
