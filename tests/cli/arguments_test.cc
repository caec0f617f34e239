// Issue 9 items 6-11 and 7: numbers, ids and subcommands given to the real `mnemo` binary, and the
// MuJoCo assets directory. Every bad argument ends in exit status 2 and a message naming it.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli/run_binary.h"

namespace {

using mnemo::clitest::RunBinary;
using mnemo::clitest::RunMnemo;
using mnemo::clitest::RunOptions;
using mnemo::clitest::RunResult;
using mnemo::clitest::TempDir;

using mnemo::clitest::Contains;

void ExpectUsageError(const std::vector<std::string>& args, const std::vector<std::string>& named) {
  const RunResult run = RunMnemo(args, RunOptions().Timeout(5));
  std::string line;
  for (const std::string& a : args) line += a + " ";
  EXPECT_EQ(run.exit_code, 2) << line << run.Describe();
  for (const std::string& part : named) EXPECT_TRUE(Contains(run.err, part)) << line << run.err;
}

TEST(CliArguments, RolloutHasItsOwnStepBound) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // With the time limit removed HalfCheetah never terminates: --max-steps cuts the episode.
  const RunResult run =
      RunMnemo({"env", "rollout", "HalfCheetah-v4", "--policy", "zero", "--episodes", "2", "-o",
                "max_episode_steps=0", "--max-steps", "30"});
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  EXPECT_TRUE(Contains(run.out, "max-steps")) << run.out;
  EXPECT_TRUE(Contains(run.out, "mean length 30.0")) << run.out;
  // The default bound is finite and shown in --help.
  const RunResult help = RunMnemo({"env", "rollout", "--help"});
  EXPECT_TRUE(Contains(help.out, "--max-steps") && Contains(help.out, "10000")) << help.out;
  const RunResult unbounded = RunMnemo({"env", "rollout", "HalfCheetah-v4", "--policy", "zero",
                                        "--episodes", "1", "-o", "max_episode_steps=0"},
                                       RunOptions().Timeout(30));
  EXPECT_EQ(unbounded.exit_code, 0) << unbounded.Describe();
  EXPECT_TRUE(Contains(unbounded.out, "mean length 10000.0")) << unbounded.out;
  // A task's own time limit below the bound still truncates as before.
  const RunResult limited =
      RunMnemo({"env", "rollout", "Reacher-v4", "--episodes", "1", "--max-steps", "1000"});
  EXPECT_TRUE(Contains(limited.out, "truncated") && Contains(limited.out, "mean length 50.0"))
      << limited.out;
}

TEST(CliArguments, NegativeAndZeroLimitsAreRefused) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectUsageError({"env", "rollout", "HalfCheetah-v4", "-o", "max_episode_steps=-1"},
                   {"max_episode_steps", "-1"});
  ExpectUsageError({"env", "rollout", "Hopper-v4", "--max-steps", "0"}, {"--max-steps", "0"});
  ExpectUsageError({"env", "rollout", "Hopper-v4", "--max-steps", "-5"}, {"--max-steps"});
  ExpectUsageError({"env", "rollout", "Hopper-v4", "--episodes", "-1"}, {"--episodes"});
}

TEST(CliArguments, OutOfRangeSeedsAreRefused) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  for (const std::string seed :
       {"-1", "99999999999999999999999", "18446744073709551616", "1.5", "0x10", "+3", " 1", ""}) {
    ExpectUsageError({"audit", "--claim", "B5", "--seed", seed}, {"--seed", "'" + seed + "'"});
    ExpectUsageError({"env", "rollout", "CartPole-v1", "--seed", seed},
                     {"--seed", "'" + seed + "'"});
  }
  // The largest seed is valid; with two episodes the second seed S + 1 would wrap.
  const RunResult max = RunMnemo(
      {"env", "rollout", "CartPole-v1", "--episodes", "1", "--seed", "18446744073709551615"});
  EXPECT_EQ(max.exit_code, 0) << max.Describe();
  EXPECT_TRUE(Contains(max.out, "seed=18446744073709551615")) << max.out;
  ExpectUsageError(
      {"env", "rollout", "CartPole-v1", "--episodes", "2", "--seed", "18446744073709551615"},
      {"--seed", "--episodes 2"});
  const RunResult audit = RunMnemo({"audit", "--claim", "B5", "--seed", "18446744073709551615"});
  EXPECT_EQ(audit.exit_code, 0) << audit.Describe();
  EXPECT_TRUE(Contains(audit.out, "seed 18446744073709551615")) << audit.out;
}

TEST(CliArguments, NonFiniteOptionValuesAreRefused) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  for (const std::string value : {"inf", "-inf", "nan", "1e400", "-1e400", "Infinity"})
    ExpectUsageError({"env", "rollout", "Hopper-v4", "-o", "ctrl_cost_weight=" + value},
                     {"ctrl_cost_weight"});
  ExpectUsageError({"env", "describe", "Hopper-v4", "-o", "healthy_z_range=0.7,1e400"},
                   {"healthy_z_range", "1e400"});
  // A range documents infinite ends (healthy_z_range defaults to (0.7, inf)).
  const RunResult range =
      RunMnemo({"env", "describe", "Hopper-v4", "-o", "healthy_z_range=0.5,inf", "--json"});
  EXPECT_EQ(range.exit_code, 0) << range.Describe();
}

TEST(CliArguments, UnknownSubcommandIsNamedWithTheValidOnes) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectUsageError({"orcale"}, {"'orcale'", "audit, env, eval, experiment, oracle, train",
                                "did you mean 'oracle'"});
  ExpectUsageError({"env", "lst"}, {"'lst'", "describe, list, rollout", "did you mean 'list'"});
  ExpectUsageError({}, {"a subcommand is required", "audit, env, eval, experiment, oracle, train"});
  ExpectUsageError({"env"}, {"a subcommand is required", "describe, list, rollout"});
  ExpectUsageError({"audit", "--no-such-flag"}, {"--no-such-flag"});
}

TEST(CliArguments, EachOptionFlagTakesOneValue) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // -o before the id does not swallow it.
  const RunResult rollout = RunMnemo({"env", "rollout", "-o", "terminate_when_unhealthy=false",
                                      "Hopper-v4", "--episodes", "1", "--max-steps", "20"});
  EXPECT_EQ(rollout.exit_code, 0) << rollout.Describe();
  EXPECT_TRUE(Contains(rollout.out, "Hopper-v4")) << rollout.out;
  const RunResult describe =
      RunMnemo({"env", "describe", "-o", "use_contact_forces=true", "Ant-v4", "--json"});
  ASSERT_EQ(describe.exit_code, 0) << describe.Describe();
  EXPECT_EQ(nlohmann::json::parse(describe.out)["obs_dim"], 111);
  // Two values after one -o: the second is an unexpected argument, named.
  ExpectUsageError({"env", "describe", "Ant-v4", "-o", "use_contact_forces=true", "extra=1"},
                   {"extra=1"});
}

TEST(CliArguments, ClaimIdsAcceptBothSpellingsAndListSaysWhatTheyAre) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectUsageError({"audit", "--list", "--claim", "nope"}, {"--claim", "'nope'", "B.1", "B5"});
  ExpectUsageError({"audit", "--claim", "nope"}, {"--claim", "'nope'"});
  ExpectUsageError({"audit", "--list", "--json", "x.json"}, {"--list", "--json"});
  const RunResult list = RunMnemo({"audit", "--list"});
  ASSERT_EQ(list.exit_code, 0) << list.Describe();
  int lines = 0;
  for (std::size_t at = 0; (at = list.out.find('\n', at)) != std::string::npos; ++at) ++lines;
  EXPECT_EQ(lines, 14) << list.out;  // the 14 ledger ids, one line each
  EXPECT_FALSE(Contains(list.out, "not described")) << list.out;
  EXPECT_TRUE(Contains(list.out, "Assumption (B5), not a lemma")) << list.out;
  EXPECT_TRUE(Contains(list.out, "Lemma B.1")) << list.out;
  for (const std::string spelling : {"B5", "B.5", "b5", "(B5)"}) {
    const RunResult one = RunMnemo({"audit", "--list", "--claim", spelling});
    EXPECT_EQ(one.exit_code, 0) << spelling << one.Describe();
    EXPECT_EQ(one.out.rfind("B5 ", 0), 0u) << spelling << ": " << one.out;
  }
  EXPECT_EQ(RunMnemo({"audit", "--list", "--claim", "b1"}).out.rfind("B.1 ", 0), 0u);
  // Both spellings at once run the claim once.
  const RunResult run = RunMnemo({"audit", "--claim", "B.5", "--claim", "B5", "--json", "-"});
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  const nlohmann::json ledger = nlohmann::json::parse(run.out);
  ASSERT_EQ(ledger["claims"].size(), 1u);
  EXPECT_EQ(ledger["claims"][0]["id"], "B5");
}

// Item 7: the MuJoCo assets directory.
TEST(CliAssets, MissingAssetsAreReportedCleanlyByEveryCommand) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir empty("no-assets");
  const RunOptions options = RunOptions().Env("MNEMO_ASSETS_DIR", empty.path());
  const RunResult list = RunMnemo({"env", "list"}, options);
  EXPECT_EQ(list.exit_code, 1) << list.Describe();
  EXPECT_TRUE(Contains(list.err, "Hopper-v4") && Contains(list.err, "MNEMO_ASSETS_DIR") &&
              Contains(list.err, empty.path()))
      << list.err;
  EXPECT_TRUE(Contains(list.out, "CartPole-v1")) << "the other tasks are still listed";
  const RunResult json = RunMnemo({"env", "list", "--json"}, options);
  EXPECT_EQ(json.exit_code, 1) << json.Describe();
  EXPECT_FALSE(nlohmann::json::parse(json.out).empty());
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"env", "describe", "Hopper-v4"},
        std::vector<std::string>{"env", "rollout", "Hopper-v4", "--episodes", "1"}}) {
    const RunResult run = RunMnemo(args, options);
    EXPECT_EQ(run.exit_code, 2) << args[1] << run.Describe();
    EXPECT_TRUE(Contains(run.err, "hopper.xml") && Contains(run.err, "MNEMO_ASSETS_DIR"))
        << run.err;
  }
  EXPECT_TRUE(Contains(RunMnemo({"env", "--help"}).out, "MNEMO_ASSETS_DIR"));
}

TEST(CliAssets, AssetsDirectoryFromTheEnvironment) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir copy("assets");
  std::filesystem::copy(std::string(MNEMO_SOURCE_DIR) + "/envs/mujoco/assets", copy.path());
  const RunResult run = RunMnemo({"env", "describe", "Hopper-v4", "--json"},
                                 RunOptions().Env("MNEMO_ASSETS_DIR", copy.path()));
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  EXPECT_EQ(nlohmann::json::parse(run.out)["xml_file"], copy / "hopper.xml");
}

TEST(CliAssets, InstalledBinaryFindsItsInstalledAssets) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const char* cmake = "/usr/bin/cmake";
  if (!std::filesystem::exists(cmake)) MNEMO_SKIP_OR_FAIL("no cmake to install with");
  TempDir prefix("prefix");
  const RunResult install = RunBinary(
      cmake,
      {"--install", MNEMO_BINARY_DIR, "--prefix", prefix.path(), "--component", "Unspecified"},
      RunOptions().Timeout(60));
  ASSERT_EQ(install.exit_code, 0) << install.Describe();
  const std::string installed = prefix / "bin/mnemo";
  ASSERT_TRUE(std::filesystem::exists(installed)) << install.out;
  const RunResult run = RunBinary(installed, {"env", "describe", "Walker2d-v4", "--json"},
                                  RunOptions().Unset("MNEMO_ASSETS_DIR"));
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  EXPECT_EQ(nlohmann::json::parse(run.out)["xml_file"],
            std::filesystem::path(prefix / "share/mnemo/mujoco/walker2d.xml")
                .lexically_normal()
                .string());
}

}  // namespace
