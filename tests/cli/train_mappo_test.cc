// `mnemo train --algo mappo` / `mnemo eval` on mpe/simple_spread, run as processes: a short run's
// files and the spec's bound on the logged metric, exact resume after a real SIGKILL (with and
// without Mnemo-π; the recurrent variant with Mnemo-π, and its evaluation), identical results for
// any thread count, `mnemo eval` reproducing the run's own final evaluation, and bad configurations
// refused before anything is written.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace {

namespace fs = std::filesystem;
using mnemo::clitest::ReadFile;
using mnemo::clitest::RunMnemo;
using mnemo::clitest::RunOptions;
using mnemo::clitest::RunResult;

fs::path MappoDir(const std::string& name) {
  return fs::path(::testing::TempDir()) / ("mnemo_train_mappo_test_" + name);
}

fs::path MappoFreshDir(const std::string& name) {
  const fs::path dir = MappoDir(name);
  fs::remove_all(dir);
  return dir;
}

// A short run on top of the mpe/simple_spread preset: 8 copies × 25 steps (200 env steps per
// iteration), 10 iterations, small networks and 2 epochs; checkpoints after the iterations at or
// past multiples of 500 steps (600, 1000, 1600, 2000), evaluations every 800 steps.
std::vector<std::string> MappoShortRun(bool mnemo,
                                       const fs::path& out,
                                       int threads = 2,
                                       bool recurrent = false) {
  std::vector<std::string> args = {"train",
                                   "--algo",
                                   "mappo",
                                   "--env",
                                   "mpe/simple_spread",
                                   "--steps",
                                   "2000",
                                   "--seed",
                                   "5",
                                   "--quiet",
                                   "--set",
                                   "mappo.n_rollout_threads=8",
                                   "--set",
                                   "mappo.hidden_size=16",
                                   "--set",
                                   "mappo.ppo_epoch=2",
                                   "--set",
                                   "train.num_threads=" + std::to_string(threads),
                                   "--set",
                                   "train.checkpoint_every=500",
                                   "--set",
                                   "train.eval_every=800",
                                   "--set",
                                   "train.eval_episodes=2",
                                   "--set",
                                   "mnemo_pi.store_per_iteration=64",
                                   "--out",
                                   out.string()};
  if (mnemo) args.push_back("--mnemo");
  if (recurrent) {
    // rmappo with rollouts of 20 steps (8 × 3 × 20 = 480 agent-steps, 48 chunks of 10; 12
    // iterations of 160 env steps): the 25-step episodes do not end with the rollouts, so the
    // GRU states in flight at a checkpoint are those of running episodes
    for (const char* kv : {"mappo.recurrent=true", "mappo.episode_length=20"}) {
      args.push_back("--set");
      args.push_back(kv);
    }
  }
  return args;
}

const std::vector<std::string> kMappoRunFiles = {"progress.csv", "episodes.csv", "eval.csv",
                                                 "config.yaml"};

void ExpectSameMappoRunFiles(const fs::path& a, const fs::path& b) {
  for (const std::string& f : kMappoRunFiles) {
    ASSERT_TRUE(fs::exists(a / f)) << (a / f);
    ASSERT_TRUE(fs::exists(b / f)) << (b / f);
    EXPECT_EQ(ReadFile((a / f).string()), ReadFile((b / f).string())) << f << " differs";
  }
}

std::vector<std::vector<std::string>> MappoCsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::vector<std::string> fields;
    std::istringstream l(line);
    for (std::string f; std::getline(l, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

TEST(TrainMappo, WritesTheRunFilesAndTheMetricRespectsTheSpreadBound) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = MappoFreshDir("files");
  const RunResult run = RunMnemo(MappoShortRun(true, out), RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited() && run.exit_code == 0) << run.Describe() << run.err;
  const std::string config = ReadFile((out / "config.yaml").string());
  EXPECT_NE(config.find("algo: mappo"), std::string::npos) << config;
  EXPECT_NE(config.find("mappo:"), std::string::npos);
  EXPECT_NE(config.find("mnemo_pi:"), std::string::npos);
  EXPECT_EQ(config.find("\nppo:\n"), std::string::npos) << "PPO's section in a MAPPO dump";
  EXPECT_NE(config.find("mpe/simple_spread"), std::string::npos);
  const auto progress = MappoCsvRows(ReadFile((out / "progress.csv").string()));
  ASSERT_EQ(progress.size(), 11u);  // header + 10 iterations
  ASSERT_EQ(progress[0][3], "average_episode_rewards");
  ASSERT_EQ(progress[0][8], "entropy");
  for (std::size_t r = 1; r < progress.size(); ++r) {
    EXPECT_EQ(progress[r][0], std::to_string(200 * r));
    // §B12: R <= −3 per step (the self-collisions alone), so a 25-step episode sums to <= −75
    EXPECT_LE(std::stod(progress[r][3]), -75.0);
    // the policy's entropy is at most ln 5
    EXPECT_LE(std::stod(progress[r][8]), 1.6095);
    EXPECT_EQ(progress[r][17], "2");  // actor steps: 2 epochs × 1 mini-batch
    EXPECT_EQ(progress[r][19], "2");  // ValueNorm updates
  }
  // 8 episodes end per iteration (25 = the horizon), each 25 long
  const auto episodes = MappoCsvRows(ReadFile((out / "episodes.csv").string()));
  ASSERT_EQ(episodes.size(), 81u);
  for (std::size_t r = 1; r < episodes.size(); ++r) EXPECT_EQ(episodes[r][3], "25");
  const auto eval = MappoCsvRows(ReadFile((out / "eval.csv").string()));
  ASSERT_EQ(eval.size(), 4u);  // 800, 1600, 2000 (the last)
  EXPECT_EQ(eval.back()[0], "2000");
  EXPECT_TRUE(fs::exists(out / "checkpoints"));
}

void ExpectMappoResumeAfterKillIsExact(bool mnemo,
                                       int kill_step,
                                       const std::string& name,
                                       bool recurrent = false) {
  const fs::path reference = MappoFreshDir(name + "_reference");
  const fs::path killed = MappoFreshDir(name + "_killed");
  const RunResult full =
      RunMnemo(MappoShortRun(mnemo, reference, 2, recurrent), RunOptions().Timeout(120));
  ASSERT_TRUE(full.Exited() && full.exit_code == 0) << full.Describe() << full.err;
  RunOptions kill = RunOptions().Timeout(120);
  kill.Env("MNEMO_TRAIN_SIGKILL_AT_STEP", std::to_string(kill_step));
  const RunResult first = RunMnemo(MappoShortRun(mnemo, killed, 2, recurrent), kill);
  ASSERT_EQ(first.signal, SIGKILL) << first.Describe() << first.err;
  ASSERT_TRUE(fs::exists(killed / "checkpoints")) << "no checkpoint before the kill";
  const RunResult resumed =
      RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(120));
  ASSERT_TRUE(resumed.Exited() && resumed.exit_code == 0) << resumed.Describe() << resumed.err;
  ExpectSameMappoRunFiles(reference, killed);
}

TEST(TrainMappo, ResumesExactlyAfterSigkillInsideARollout) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // step 1208 is inside iteration 7 (1200 < 1208 < 1400); the last checkpoint is at 1000 and
  // iteration 6's rows and episodes were written after it
  ExpectMappoResumeAfterKillIsExact(false, 1208, "inside");
}

TEST(TrainMappo, WithMnemoResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // right after iteration 7's rows (1400), with the memory filled since iteration 1
  ExpectMappoResumeAfterKillIsExact(true, 1400, "mnemo");
}

TEST(TrainMappo, RecurrentWithMnemoResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // rmappo + Mnemo-π: killed inside iteration 8 (1120 < 1208 < 1280); the checkpoint after
  // iteration 7 (1120) carries the actor's and critic's GRU states of episodes 20 steps old
  ExpectMappoResumeAfterKillIsExact(true, 1208, "recurrent", true);
  // `mnemo eval` runs the recurrent policy with its state carried: the run's last evaluation
  const fs::path out = MappoDir("recurrent_reference");  // the uninterrupted run above
  const RunResult e = RunMnemo({"eval", out.string(), "--episodes", "2"}, RunOptions().Timeout(60));
  ASSERT_TRUE(e.Exited() && e.exit_code == 0) << e.Describe() << e.err;
  const auto eval = MappoCsvRows(ReadFile((out / "eval.csv").string()));
  ASSERT_EQ(eval.back()[0], "1920");
  std::smatch m;
  static const std::regex re("mean return (-?[0-9.e+-]+)");
  ASSERT_TRUE(std::regex_search(e.out, m, re)) << e.out;
  EXPECT_NEAR(std::stod(m[1].str()), std::stod(eval.back()[1]), 0.0051) << e.out;
  const std::string config = ReadFile((out / "config.yaml").string());
  EXPECT_NE(config.find("recurrent: true"), std::string::npos) << config;
}

TEST(TrainMappo, RunsAreIdenticalForAnyThreadCount) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path one = MappoFreshDir("threads_1");
  const fs::path two = MappoFreshDir("threads_2");
  const RunResult ra = RunMnemo(MappoShortRun(false, one, 1), RunOptions().Timeout(120));
  const RunResult rb = RunMnemo(MappoShortRun(false, two, 2), RunOptions().Timeout(120));
  ASSERT_TRUE(ra.Exited() && ra.exit_code == 0) << ra.Describe() << ra.err;
  ASSERT_TRUE(rb.Exited() && rb.exit_code == 0) << rb.Describe() << rb.err;
  for (const char* f : {"progress.csv", "episodes.csv", "eval.csv"})
    EXPECT_EQ(ReadFile((one / f).string()), ReadFile((two / f).string())) << f << " differs";
}

TEST(TrainMappo, EvalReproducesTheFinalEvaluation) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = MappoFreshDir("eval");
  const RunResult run = RunMnemo(MappoShortRun(false, out), RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited() && run.exit_code == 0) << run.Describe() << run.err;
  const RunResult e = RunMnemo({"eval", out.string(), "--episodes", "2"}, RunOptions().Timeout(60));
  ASSERT_TRUE(e.Exited() && e.exit_code == 0) << e.Describe() << e.err;
  const auto eval = MappoCsvRows(ReadFile((out / "eval.csv").string()));
  ASSERT_EQ(eval.back()[0], "2000");
  const double run_mean = std::stod(eval.back()[1]);
  std::smatch m;
  static const std::regex re("mean return (-?[0-9.e+-]+)");
  ASSERT_TRUE(std::regex_search(e.out, m, re)) << e.out;
  EXPECT_NEAR(std::stod(m[1].str()), run_mean, 0.0051) << e.out;  // printed with 2 decimals
  EXPECT_NE(e.out.find("length 25"), std::string::npos) << e.out;
}

void ExpectMappoRefused(const std::vector<std::string>& args,
                        const std::string& expected,
                        const fs::path& out) {
  const RunResult run = RunMnemo(args, RunOptions().Timeout(60));
  ASSERT_TRUE(run.Exited()) << run.Describe();
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find(expected), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(out / "config.yaml")) << "a refused run wrote files";
}

TEST(TrainMappo, BadConfigurationsAreRefusedBeforeTraining) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = MappoFreshDir("refused");
  const std::string o = out.string();
  // MAPPO on a single-agent task; PPO on a multi-agent one
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "CartPole-v1", "--out", o},
                     "train.env_id", out);
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "CartPole-v1", "--out", o},
                     "CartPole-v1", out);
  ExpectMappoRefused({"train", "--algo", "ppo", "--env", "mpe/simple_spread", "--out", o},
                     "--algo mappo", out);
  // rmappo: 9600 steps are not cut into chunks of 7
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "mpe/simple_spread", "--set",
                      "mappo.recurrent=true", "--set", "mappo.data_chunk_length=7", "--out", o},
                     "mappo.data_chunk_length", out);
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "mpe/simple_spread", "--set",
                      "mappo.recurrent=true", "--set", "mappo.data_chunk_length=0", "--out", o},
                     "(got 0)", out);
  // 25 × 128 × 3 = 9600 rows: 7 mini-batches do not divide them
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "mpe/simple_spread", "--set",
                      "mappo.num_mini_batch=7", "--out", o},
                     "mappo.num_mini_batch", out);
  ExpectMappoRefused(
      {"train", "--algo", "mappo", "--env", "mpe/simple_spread", "--steps", "100", "--out", o},
      "train.total_steps", out);
  ExpectMappoRefused({"train", "--algo", "mappo", "--env", "mpe/simple_spread", "--set",
                      "mappo.clip_param=-1", "--out", o},
                     "mappo.clip_param", out);
}

}  // namespace
