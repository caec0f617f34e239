// `mnemo env list | describe | rollout` (cli/env/command.h), run as a process.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace {

using mnemo::clitest::MnemoBinary;

struct ProcessResult {
  int exit_code;
  std::string output;  // stdout, then stderr
};

// `mnemo ARGS` (split at spaces; no argument here contains one), through the shared runner.
ProcessResult Mnemo(const std::string& args) {
  std::vector<std::string> argv;
  std::istringstream words(args);
  for (std::string word; words >> word;) argv.push_back(word);
  const mnemo::clitest::RunResult run = mnemo::clitest::RunMnemo(argv);
  return {run.Exited() ? run.exit_code : -1, run.out + run.err};
}

TEST(EnvCommand, ListNamesEveryTaskWithItsDimensions) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const ProcessResult run = Mnemo("env list --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json list = nlohmann::json::parse(run.output);
  bool hopper = false, lander = false;
  for (const auto& e : list) {
    if (e["id"] == "Hopper-v4") {
      hopper = true;
      EXPECT_EQ(e["obs_dim"], 11);
      EXPECT_EQ(e["act_dim"], 3);
      EXPECT_EQ(e["max_episode_steps"], 1000);
    }
    if (e["id"] == "LunarLander-v2") {
      lander = true;
      EXPECT_EQ(e["discrete_actions"], 4);
    }
  }
  EXPECT_TRUE(hopper && lander);
  EXPECT_GE(list.size(), 17u);
}

TEST(EnvCommand, DescribeGivesSpacesTimingAndTheCompiledModel) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const ProcessResult run = Mnemo("env describe Ant-v4 --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json d = nlohmann::json::parse(run.output);
  EXPECT_EQ(d["id"], "Ant-v4");
  EXPECT_EQ(d["obs_dim"], 27);
  EXPECT_EQ(d["act_dim"], 8);
  EXPECT_EQ(d["frame_skip"], 5);
  EXPECT_DOUBLE_EQ(d["timestep"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(d["dt"].get<double>(), 0.05);
  EXPECT_EQ(d["max_episode_steps"], 1000);
  EXPECT_EQ(d["body_mass"].size(), 14u);
  EXPECT_EQ(d["gear"].size(), 8u);
  EXPECT_EQ(d["ctrlrange"][0][1], 1.0);
  EXPECT_TRUE(d["jnt_range"][0].is_null());  // the free joint is unlimited
  EXPECT_EQ(d["action_low"].size(), 8u);
  const ProcessResult with_option = Mnemo("env describe Ant-v4 -o use_contact_forces=true --json");
  ASSERT_EQ(with_option.exit_code, 0) << with_option.output;
  EXPECT_EQ(nlohmann::json::parse(with_option.output)["obs_dim"], 111);
}

TEST(EnvCommand, RolloutPrintsEpisodesAndWritesEveryStepToCsv) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const std::string csv = ::testing::TempDir() + "mnemo_env_rollout.csv";
  const ProcessResult run =
      Mnemo("env rollout Reacher-v4 --policy zero --episodes 2 --seed 3 --csv " + csv);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("mean return"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("truncated"), std::string::npos) << run.output;  // 50-step limit
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 2 * 50);  // header + 2 episodes × 50 steps
  // Same seed, same numbers.
  EXPECT_EQ(Mnemo("env rollout Reacher-v4 --policy random --episodes 2 --seed 3").output,
            Mnemo("env rollout Reacher-v4 --policy random --episodes 2 --seed 3").output);
}

TEST(EnvCommand, HeuristicPolicyLandsTheLunarLander) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const ProcessResult run =
      Mnemo("env rollout LunarLander-v2 --policy heuristic --episodes 3 --seed 0");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto at = run.output.find("mean return ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_GT(std::stod(run.output.substr(at + 12)), 200.0) << run.output;
}

TEST(EnvCommand, BadArgumentsExitWithTwoAndSayWhy) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const ProcessResult unknown_id = Mnemo("env describe Hopper-v9");
  EXPECT_EQ(unknown_id.exit_code, 2);
  EXPECT_NE(unknown_id.output.find("Hopper-v4"), std::string::npos) << unknown_id.output;
  const ProcessResult unknown_option = Mnemo("env rollout Hopper-v4 -o ctrl_cost=1");
  EXPECT_EQ(unknown_option.exit_code, 2);
  EXPECT_NE(unknown_option.output.find("ctrl_cost_weight"), std::string::npos)
      << unknown_option.output;
  const ProcessResult no_heuristic = Mnemo("env rollout Hopper-v4 --policy heuristic");
  EXPECT_EQ(no_heuristic.exit_code, 2);
  EXPECT_NE(no_heuristic.output.find("LunarLander-v2"), std::string::npos) << no_heuristic.output;
  EXPECT_EQ(Mnemo("env rollout Hopper-v4 --policy smart").exit_code, 2);
  EXPECT_EQ(Mnemo("env rollout Hopper-v4 --episodes 0").exit_code, 2);
}

}  // namespace
