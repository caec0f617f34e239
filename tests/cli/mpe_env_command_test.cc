// `mnemo env describe | rollout` for the multi-agent tasks (mpe/simple_spread, _v3), run as a
// process: per-agent spaces and the centralised state; --actions with one line per step and one
// action per agent; the CSV's reward_<i> columns (the rewards checked against
// specs/mpe-mappo.md §A10 T2).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace {

struct MpeCliResult {
  int exit_code;
  std::string output;  // stdout, then stderr
};

MpeCliResult MpeMnemo(const std::string& args) {
  std::vector<std::string> argv;
  std::istringstream words(args);
  for (std::string word; words >> word;) argv.push_back(word);
  const mnemo::clitest::RunResult run = mnemo::clitest::RunMnemo(argv);
  return {run.Exited() ? run.exit_code : -1, run.out + run.err};
}

std::string MpeCliFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::vector<std::vector<std::string>> MpeCliCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(MpeEnvCommand, DescribeShowsPerAgentSpacesAndTheCentralisedState) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const MpeCliResult run = MpeMnemo("env describe mpe/simple_spread --json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json d = nlohmann::json::parse(run.output);
  EXPECT_EQ(d["num_agents"], 3);
  ASSERT_EQ(d["agents"].size(), 3u);
  for (const nlohmann::json& agent : d["agents"]) {
    EXPECT_EQ(agent["obs_dim"], 18);  // 4 + 2L + 4(N − 1)
    EXPECT_EQ(agent["discrete_actions"], 5);
  }
  EXPECT_EQ(d["state_dim"], 54);  // N · 18
  EXPECT_EQ(d["horizon"], 25);
  const MpeCliResult four = MpeMnemo("env describe mpe/simple_spread_v3 -o num_agents=4");
  ASSERT_EQ(four.exit_code, 0) << four.output;
  EXPECT_NE(four.output.find("state_dim          96"), std::string::npos) << four.output;
  EXPECT_NE(four.output.find("agent 3"), std::string::npos) << four.output;
}

TEST(MpeEnvCommand, RolloutReplaysOneActionPerAgentAndWritesPerAgentRewards) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const std::string actions = MpeCliFile("mnemo_mpe_t2.txt", "1,3,0\n2,4,1\n0,0,0\n1,1,1\n");
  const std::string csv = ::testing::TempDir() + "mnemo_mpe_t2.csv";
  const MpeCliResult run =
      MpeMnemo("env rollout mpe/simple_spread --seed 1 --actions " + actions + " --csv " + csv);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::vector<std::vector<std::string>> rows = MpeCliCsv(csv);
  ASSERT_EQ(rows.size(), 1u + 4u);
  const std::vector<std::string>& header = rows[0];
  ASSERT_GE(header.size(), 11u);
  EXPECT_EQ(header[2], "reward");
  EXPECT_EQ(header[5], "reward_0");
  EXPECT_EQ(header[6], "reward_1");
  EXPECT_EQ(header[7], "reward_2");
  EXPECT_EQ(header[8], "action_0");
  EXPECT_EQ(header[10], "action_2");
  EXPECT_EQ(header.size(), 11u + 3u * 18u);
  // The spec's T2 shared rewards (every agent receives the same R).
  const double expected[] = {-6.102084255266081, -6.103721401610993, -6.108453467308907,
                             -5.996552541289958};
  for (int t = 0; t < 4; ++t) {
    ASSERT_EQ(rows[t + 1].size(), header.size());
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(std::strtod(rows[t + 1][5 + i].c_str(), nullptr), expected[t]) << "step " << t;
    EXPECT_EQ(std::strtod(rows[t + 1][2].c_str(), nullptr), expected[t]);
  }
  EXPECT_EQ(rows[1][8], "1");
  EXPECT_EQ(rows[1][9], "3");
  EXPECT_EQ(rows[2][10], "1");
}

TEST(MpeEnvCommand, RolloutEndsEpisodesAtTheHorizon) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  std::string noops;
  for (int k = 0; k < 30; ++k) noops += "0,0,0,0\n";
  const std::string actions = MpeCliFile("mnemo_mpe_noops.txt", noops);
  const std::string csv = ::testing::TempDir() + "mnemo_mpe_noops.csv";
  const MpeCliResult run = MpeMnemo("env rollout mpe/simple_spread_v3 -o num_agents=4 --actions " +
                                    actions + " --csv " + csv);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("25  truncated"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("5 actions-end"), std::string::npos) << run.output;
  const std::vector<std::vector<std::string>> rows = MpeCliCsv(csv);
  ASSERT_EQ(rows.size(), 1u + 30u);
  EXPECT_EQ(rows[0][8], "reward_3");
  EXPECT_EQ(rows[25][4], "1");  // truncated on step 25
  EXPECT_EQ(rows[24][4], "0");
}

TEST(MpeEnvCommand, BadMultiAgentArgumentsExitWithTwo) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const std::string short_line = MpeCliFile("mnemo_mpe_short.txt", "1,3,0\n1,3\n");
  MpeCliResult run = MpeMnemo("env rollout mpe/simple_spread --actions " + short_line);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("line 2"), std::string::npos) << run.output;
  const std::string bad_action = MpeCliFile("mnemo_mpe_bad.txt", "1,5,0\n");
  run = MpeMnemo("env rollout mpe/simple_spread --actions " + bad_action);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("agent 1"), std::string::npos) << run.output;
  run = MpeMnemo("env rollout mpe/simple_spread --policy heuristic");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  run = MpeMnemo("env describe mpe/simple_spread -o num_landmarks=0");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("num_landmarks"), std::string::npos) << run.output;
}

}  // namespace
