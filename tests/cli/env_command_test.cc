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
  bool hopper = false, lander = false, spread = false;
  for (const auto& e : list) {
    if (e["id"] == "mpe/simple_spread") {  // listed, so that suites and scripts can find it
      spread = true;
      EXPECT_EQ(e["agents"], 3);
      EXPECT_EQ(e["obs_dim"], 18);
      EXPECT_EQ(e["discrete_actions"], 5);
      EXPECT_EQ(e["state_dim"], 54);
      EXPECT_EQ(e["max_episode_steps"], 25);
    }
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
  EXPECT_TRUE(hopper && lander && spread);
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

// Writes `text` to a file under the test temp dir and returns its path.
std::string EnvCommandActionsFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(EnvCommand, DescribeListsTheMinAtarChannels) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const ProcessResult run = Mnemo("env describe MinAtar/Breakout-v1 --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json d = nlohmann::json::parse(run.output);
  EXPECT_EQ(d["obs_dim"], 400);
  EXPECT_EQ(d["discrete_actions"], 3);
  EXPECT_EQ(d["observation_shape"], nlohmann::json({10, 10, 4}));
  EXPECT_EQ(d["channels"], nlohmann::json({"paddle", "ball", "trail", "brick"}));
  EXPECT_EQ(d["max_episode_steps"], 0);
}

// Breakout's right start (seed 1) with no-ops ends on step 16 with one brick (specs/minatar.md §3);
// the left start (seeds 2 and 3) ends on step 6 with none. 30 no-ops: episode 0 (seed 1) takes 16,
// episodes 1 and 2 take 6 each, episode 3 (seed 4) is cut after the remaining 2.
TEST(EnvCommand, RolloutReplaysActionsAcrossEpisodes) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  std::string noops;
  for (int k = 0; k < 30; ++k) noops += "0\n";
  const std::string file = EnvCommandActionsFile("mnemo_env_actions_noop.txt", noops);
  const std::string csv = ::testing::TempDir() + "mnemo_env_actions.csv";
  const ProcessResult run = Mnemo(
      "env rollout MinAtar/Breakout-v0 -o sticky_action_prob=0 --seed 1 "
      "--actions " +
      file + " --csv " + csv);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("      0         1.0000      16 terminated"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("      1         0.0000       6 terminated"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("      2         0.0000       6 terminated"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("      3         0.0000       2 actions-end"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("over 4 episodes"), std::string::npos) << run.output;
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 30);
  // --episodes bounds the replay; the unused actions are reported.
  const ProcessResult two = Mnemo(
      "env rollout MinAtar/Breakout-v0 -o sticky_action_prob=0 --seed 1 "
      "--episodes 2 --actions " +
      file);
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_NE(two.output.find("8 of the 30 actions"), std::string::npos) << two.output;
  // Box actions: comma-separated, one coordinate each.
  const std::string box = EnvCommandActionsFile("mnemo_env_actions_box.txt", "0.5\n-1\n2\n");
  const ProcessResult pendulum = Mnemo("env rollout Pendulum-v1 --actions " + box);
  ASSERT_EQ(pendulum.exit_code, 0) << pendulum.output;
  EXPECT_NE(pendulum.output.find("3 actions-end"), std::string::npos) << pendulum.output;
}

TEST(EnvCommand, RolloutActionsFileErrorsNameTheLine) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const auto expect_usage = [](const std::string& args, const std::string& needle) {
    const ProcessResult run = Mnemo(args);
    EXPECT_EQ(run.exit_code, 2) << args << "\n" << run.output;
    EXPECT_NE(run.output.find(needle), std::string::npos) << args << "\n" << run.output;
  };
  const std::string out_of_space = EnvCommandActionsFile("mnemo_env_actions_bad1.txt", "0\n2\n3\n");
  expect_usage("env rollout MinAtar/Breakout-v1 --actions " + out_of_space, "line 3");
  expect_usage("env rollout MinAtar/Breakout-v1 --actions " + out_of_space, "'3'");
  const std::string not_a_number = EnvCommandActionsFile("mnemo_env_actions_bad2.txt", "1\nup\n");
  expect_usage("env rollout MinAtar/Breakout-v0 --actions " + not_a_number, "line 2");
  expect_usage("env rollout MinAtar/Breakout-v0 --actions " + not_a_number, "'up'");
  const std::string fraction = EnvCommandActionsFile("mnemo_env_actions_bad3.txt", "1.5\n");
  expect_usage("env rollout MinAtar/Breakout-v0 --actions " + fraction, "line 1");
  const std::string wide = EnvCommandActionsFile("mnemo_env_actions_bad4.txt", "0.1,0.2\n");
  expect_usage("env rollout Pendulum-v1 --actions " + wide, "expected 1 value");
  const std::string beyond = EnvCommandActionsFile("mnemo_env_actions_bad5.txt", "0\n2.5\n");
  expect_usage("env rollout Pendulum-v1 --actions " + beyond, "line 2");
  expect_usage("env rollout Pendulum-v1 --actions " + beyond, "outside the action space");
  const std::string empty = EnvCommandActionsFile("mnemo_env_actions_bad6.txt", "");
  expect_usage("env rollout Pendulum-v1 --actions " + empty, "no actions");
  expect_usage("env rollout Pendulum-v1 --actions /nonexistent/mnemo_actions.txt", "cannot open");
  const std::string fine = EnvCommandActionsFile("mnemo_env_actions_ok.txt", "0\n");
  EXPECT_EQ(Mnemo("env rollout Pendulum-v1 --policy zero --actions " + fine).exit_code, 2);
}

}  // namespace
