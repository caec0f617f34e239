// `mnemo train` / `mnemo eval` (cli/train/command.h), run as processes: exact resume after a real
// SIGKILL, refusals before anything is written, the run files and the evaluation's output.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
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

// A fresh empty directory under the test's temporary directory.
fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("mnemo_train_test_" + name);
  fs::remove_all(dir);
  return dir;
}

// A short Pendulum run that still does everything: warm-up, updates, delayed actor updates,
// several checkpoints (each at the episode boundary after a multiple of 700 steps), progress rows,
// evaluations. ~3000 updates of 32-32 networks: about a second.
std::vector<std::string> ShortRun(const std::string& algo, bool mnemo, const fs::path& out) {
  std::vector<std::string> args = {"train",       "--algo",
                                   algo,          "--env",
                                   "Pendulum-v1", "--steps",
                                   "3000",        "--seed",
                                   "7",           "--quiet",
                                   "--set",       algo + ".actor_hidden=[32,32]",
                                   "--set",       algo + ".critic_hidden=[32,32]",
                                   "--set",       algo + ".batch_size=64",
                                   "--set",       algo + ".learning_starts=200",
                                   "--set",       "train.checkpoint_every=700",
                                   "--set",       "train.eval_every=1000",
                                   "--set",       "train.eval_episodes=2",
                                   "--set",       "train.log_every=250",
                                   "--out",       out.string()};
  if (mnemo) args.push_back("--mnemo");
  return args;
}

const std::vector<std::string> kRunFiles = {"progress.csv", "episodes.csv", "eval.csv",
                                            "config.yaml"};

void ExpectSameRunFiles(const fs::path& a, const fs::path& b) {
  for (const std::string& f : kRunFiles) {
    ASSERT_TRUE(fs::exists(a / f)) << (a / f);
    ASSERT_TRUE(fs::exists(b / f)) << (b / f);
    EXPECT_EQ(ReadFile((a / f).string()), ReadFile((b / f).string())) << f << " differs";
  }
}

int CountLines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// Trains uninterrupted into `reference`; trains again into `killed`, SIGKILLed right after step
// `kill_step` by the binary itself; resumes; the run files must be byte-identical.
void ExpectResumeAfterKillIsExact(const std::string& algo,
                                  bool mnemo,
                                  int kill_step,
                                  const std::string& name) {
  const fs::path reference = FreshDir(name + "_reference");
  const fs::path killed = FreshDir(name + "_killed");
  const RunResult full = RunMnemo(ShortRun(algo, mnemo, reference), RunOptions().Timeout(120));
  ASSERT_TRUE(full.Exited() && full.exit_code == 0) << full.Describe() << full.err;

  RunOptions kill = RunOptions().Timeout(120);
  kill.Env("MNEMO_TRAIN_SIGKILL_AT_STEP", std::to_string(kill_step));
  const RunResult first = RunMnemo(ShortRun(algo, mnemo, killed), kill);
  ASSERT_EQ(first.signal, SIGKILL) << first.Describe() << first.err;
  // The killed run stopped mid-way: it has a checkpoint before kill_step and rows after it
  // that resume must drop.
  ASSERT_TRUE(fs::exists(killed / "checkpoints")) << "no checkpoint before the kill";
  const int rows_at_kill = CountLines(ReadFile((killed / "episodes.csv").string()));
  EXPECT_LT(rows_at_kill, CountLines(ReadFile((reference / "episodes.csv").string())));

  const RunResult resumed =
      RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(120));
  ASSERT_TRUE(resumed.Exited() && resumed.exit_code == 0) << resumed.Describe() << resumed.err;
  ExpectSameRunFiles(reference, killed);
}

TEST(TrainCommand, Td3ResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // Steps 1500 > the checkpoint at 800 (the episode end after 700); rows 1000, 1250, 1500 and
  // the evaluation at 1000 were written after it.
  ExpectResumeAfterKillIsExact("td3", false, 1500, "td3");
}

TEST(TrainCommand, Td3WithMnemoResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectResumeAfterKillIsExact("td3", true, 2190, "td3_mnemo");
}

TEST(TrainCommand, DdpgWithMnemoResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectResumeAfterKillIsExact("ddpg", true, 1333, "ddpg_mnemo");
}

// A kill from outside at a moment the test does not choose (possibly during a checkpoint write
// or before the first checkpoint): resuming still reproduces the uninterrupted run.
TEST(TrainCommand, KilledFromOutsideAtAnyMomentResumesExactly) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path reference = FreshDir("outside_reference");
  const RunResult full = RunMnemo(ShortRun("td3", true, reference), RunOptions().Timeout(120));
  ASSERT_TRUE(full.Exited() && full.exit_code == 0) << full.Describe() << full.err;
  for (double seconds : {0.002, 0.05, 0.4, 0.9}) {
    const fs::path killed = FreshDir("outside_killed");
    RunOptions kill = RunOptions().Timeout(seconds);
    kill.timeout_signal = SIGKILL;
    const RunResult first = RunMnemo(ShortRun("td3", true, killed), kill);
    ASSERT_TRUE(first.started);
    if (!fs::exists(killed / "config.yaml")) {
      // Killed before the run started (config.yaml is written first, atomically): --resume says
      // so, and the original command, run again, is accepted (the directory counts as empty).
      const RunResult resume =
          RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(60));
      EXPECT_EQ(resume.exit_code, 2) << resume.err;
      EXPECT_NE(resume.err.find("never started"), std::string::npos) << resume.err;
      const RunResult again = RunMnemo(ShortRun("td3", true, killed), RunOptions().Timeout(120));
      ASSERT_TRUE(again.Exited() && again.exit_code == 0)
          << "killed after " << seconds << " s, run again: " << again.Describe() << again.err;
      ExpectSameRunFiles(reference, killed);
      continue;
    }
    const RunResult resumed =
        RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(120));
    ASSERT_TRUE(resumed.Exited() && resumed.exit_code == 0)
        << "killed after " << seconds << " s: " << resumed.Describe() << resumed.err;
    ExpectSameRunFiles(reference, killed);
  }
}

TEST(TrainCommand, WritesTheRunFiles) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("files");
  const RunResult run = RunMnemo(ShortRun("td3", true, out), RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited() && run.exit_code == 0) << run.Describe() << run.err;
  const std::string config = ReadFile((out / "config.yaml").string());
  for (const char* key :
       {"mnemo_version:", "git_revision:", "cpu:", "algo: td3", "env_id: Pendulum-v1",
        "total_steps: 3000", "seed: 7", "mnemo: true", "actor_hidden: [32, 32]"})
    EXPECT_NE(config.find(key), std::string::npos) << key << " missing from config.yaml";
  const std::string progress = ReadFile((out / "progress.csv").string());
  EXPECT_EQ(CountLines(progress), 1 + 3000 / 250);
  for (const char* column :
       {"qf1_loss", "actor_loss", "mnemo_beta", "mnemo_lambda", "mnemo_retrieval_distance",
        "mnemo_memory_size", "mnemo_fused_variance", "mnemo_instantaneous_variance"})
    EXPECT_NE(progress.find(column), std::string::npos) << column;
  // Pendulum episodes are 200 steps long and never terminate.
  const std::string episodes = ReadFile((out / "episodes.csv").string());
  EXPECT_EQ(CountLines(episodes), 1 + 3000 / 200);
  EXPECT_NE(episodes.find("\n200,0,"), std::string::npos);
  // Evaluations at 1000, 2000, 3000.
  const std::string eval = ReadFile((out / "eval.csv").string());
  EXPECT_EQ(CountLines(eval), 1 + 3);
  EXPECT_NE(eval.find("\n3000,"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "checkpoints"));
}

TEST(TrainCommand, EvalPrintsEpisodesAndTheirMean) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("eval");
  const RunResult run = RunMnemo(ShortRun("ddpg", false, out), RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited() && run.exit_code == 0) << run.Describe() << run.err;
  const RunResult eval =
      RunMnemo({"eval", out.string(), "--episodes", "3", "--seed", "5"}, RunOptions().Timeout(60));
  ASSERT_TRUE(eval.Exited() && eval.exit_code == 0) << eval.Describe() << eval.err;
  std::vector<double> returns;
  const std::regex episode(R"(episode \d+: return (\S+) length 200)");
  for (std::sregex_iterator it(eval.out.begin(), eval.out.end(), episode), end; it != end; ++it)
    returns.push_back(std::stod((*it)[1]));
  ASSERT_EQ(returns.size(), 3u) << eval.out;
  double mean = 0.0, var = 0.0;
  for (double r : returns) mean += r / 3.0;
  for (double r : returns) var += (r - mean) * (r - mean) / 3.0;
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(eval.out, m, std::regex(R"(mean return (\S+) ± (\S+) over 3 episodes)")))
      << eval.out;
  EXPECT_NEAR(std::stod(m[1]), mean, 0.006);
  EXPECT_NEAR(std::stod(m[2]), std::sqrt(var), 0.006);
  // The final evaluation of the run used the same actor: the same episodes give the same returns.
  const RunResult again =
      RunMnemo({"eval", out.string(), "--episodes", "3", "--seed", "5"}, RunOptions().Timeout(60));
  EXPECT_EQ(again.out, eval.out);
}

// Refused before anything is written: exit 2, the message names the key/flag and the value.
void ExpectRefused(const std::vector<std::string>& args,
                   const std::string& expected,
                   const fs::path& out) {
  const RunResult run = RunMnemo(args, RunOptions().Timeout(60));
  ASSERT_TRUE(run.Exited()) << run.Describe();
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find(expected), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(out / "config.yaml")) << "a refused run wrote files";
}

TEST(TrainCommand, BadConfigurationsAreRefusedBeforeTraining) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("refused");
  const std::string o = out.string();
  ExpectRefused({"train", "--algo", "td3", "--env", "CartPole-v1", "--out", o}, "CartPole-v1", out);
  ExpectRefused({"train", "--algo", "td3", "--env", "CartPole-v1", "--out", o}, "Discrete", out);
  ExpectRefused({"train", "--algo", "ppo", "--env", "Pendulum-v1", "--set", "ppo.num_minibatches=7",
                 "--out", o},
                "ppo.num_minibatches", out);
  ExpectRefused({"train", "--env", "Pendulum-v1", "--set", "td3.gama=0.9", "--out", o}, "td3.gamma",
                out);
  ExpectRefused({"train", "--env", "Pendulum-v1", "--set", "td3.gamma=1.5", "--out", o}, "1.5",
                out);
  ExpectRefused({"train", "--env", "Pendulum-v1", "--set", "td3.tau=fast", "--out", o}, "fast",
                out);
  ExpectRefused({"train", "--env", "Pendulm-v1", "--out", o}, "Pendulum-v1", out);
  ExpectRefused(
      {"train", "--env", "Pendulum-v1", "--mnemo", "--set", "mnemo.memory.capacity=-3", "--out", o},
      "mnemo.memory.capacity", out);
  ExpectRefused({"train", "--env", "Pendulum-v1"}, "--out", out);
}

TEST(TrainCommand, NonEmptyOutputNeedsResumeOrForce) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("nonempty");
  fs::create_directories(out);
  mnemo::clitest::WriteFile((out / "notes.txt").string(), "mine");
  ExpectRefused({"train", "--env", "Pendulum-v1", "--steps", "300", "--out", out.string()},
                "not empty", out);
  EXPECT_EQ(ReadFile((out / "notes.txt").string()), "mine");
  // --resume refuses flags that would change the run.
  const RunResult both = RunMnemo({"train", "--resume", out.string(), "--env", "Pendulum-v1"},
                                  RunOptions().Timeout(60));
  EXPECT_EQ(both.exit_code, 2) << both.err;
  EXPECT_NE(both.err.find("--env"), std::string::npos) << both.err;
  // --resume of a directory that is not a run.
  const RunResult not_a_run =
      RunMnemo({"train", "--resume", out.string()}, RunOptions().Timeout(60));
  EXPECT_EQ(not_a_run.exit_code, 2) << not_a_run.err;
  EXPECT_NE(not_a_run.err.find("config.yaml"), std::string::npos) << not_a_run.err;
}

TEST(TrainCommand, DivergenceStopsAndKeepsTheLastGoodCheckpoint) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // An absurd critic learning rate with the first update after the checkpoint at step 800 (the
  // episode end after 700): the Q values overflow at once, at step 901 or soon after.
  const fs::path out = FreshDir("diverge");
  std::vector<std::string> args = ShortRun("td3", false, out);
  args.insert(args.end() - 2, {"--set", "td3.critic_optimizer.learning_rate=1e30", "--set",
                               "td3.learning_starts=900"});
  const RunResult run = RunMnemo(args, RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited()) << run.Describe();
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_NE(run.err.find("diverged at step 9"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("not finite"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("ckpt-000000000800.bin"), std::string::npos) << run.err;
  // No checkpoint was written after the divergence: the newest is still step 800 and it loads.
  const RunResult eval =
      RunMnemo({"eval", out.string(), "--episodes", "1"}, RunOptions().Timeout(60));
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("(step 800)"), std::string::npos) << eval.out;
}

TEST(TrainCommand, ResumeRefusesAnEditedConfig) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("edited");
  RunOptions kill = RunOptions().Timeout(120);
  kill.Env("MNEMO_TRAIN_SIGKILL_AT_STEP", "1500");
  const RunResult first = RunMnemo(ShortRun("td3", false, out), kill);
  ASSERT_EQ(first.signal, SIGKILL) << first.Describe() << first.err;
  const fs::path config = out / "config.yaml";
  std::string yaml = ReadFile(config.string());
  const std::size_t at = yaml.find("tau: 0.005");
  ASSERT_NE(at, std::string::npos) << yaml;
  yaml.replace(at, 10, "tau: 0.5");
  mnemo::clitest::WriteFile(config.string(), yaml);
  const RunResult run =
      RunMnemo({"train", "--resume", out.string(), "--quiet"}, RunOptions().Timeout(120));
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find("differs from the configuration"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("tau: 0.5"), std::string::npos) << run.err;
}

// ---- PPO (agents/train/on_policy_trainer.h)
// ------------------------------------------------------

// A short PPO run that does everything: 2 copies x 256 steps (12 iterations of 512 env steps),
// Pendulum's 200-step truncations (bootstrapped from the final observation), observation and
// reward normalisation, checkpoints after the iterations at or past multiples of 1500 steps
// (steps 1536, 3072, 4608, 6144), evaluations every 2048 steps.
std::vector<std::string> PpoShortRun(const std::string& env,
                                     bool mnemo,
                                     const fs::path& out,
                                     const std::string& steps = "6144") {
  std::vector<std::string> args = {"train",    "--algo",
                                   "ppo",      "--env",
                                   env,        "--steps",
                                   steps,      "--seed",
                                   "3",        "--quiet",
                                   "--preset", "none",
                                   "--set",    "ppo.num_envs=2",
                                   "--set",    "ppo.num_steps=256",
                                   "--set",    "ppo.num_minibatches=4",
                                   "--set",    "ppo.update_epochs=2",
                                   "--set",    "ppo.actor_hidden=[32,32]",
                                   "--set",    "ppo.critic_hidden=[32,32]",
                                   "--set",    "train.checkpoint_every=1500",
                                   "--set",    "train.eval_every=2048",
                                   "--set",    "train.eval_episodes=2",
                                   "--out",    out.string()};
  if (mnemo) args.push_back("--mnemo");
  return args;
}

// As ExpectResumeAfterKillIsExact, for PPO: the kill comes at the first vector step >= kill_step,
// inside a rollout or right after an iteration's rows.
void ExpectPpoResumeAfterKillIsExact(const std::string& env,
                                     bool mnemo,
                                     int kill_step,
                                     const std::string& name) {
  const fs::path reference = FreshDir(name + "_reference");
  const fs::path killed = FreshDir(name + "_killed");
  const RunResult full = RunMnemo(PpoShortRun(env, mnemo, reference), RunOptions().Timeout(120));
  ASSERT_TRUE(full.Exited() && full.exit_code == 0) << full.Describe() << full.err;
  RunOptions kill = RunOptions().Timeout(120);
  kill.Env("MNEMO_TRAIN_SIGKILL_AT_STEP", std::to_string(kill_step));
  const RunResult first = RunMnemo(PpoShortRun(env, mnemo, killed), kill);
  ASSERT_EQ(first.signal, SIGKILL) << first.Describe() << first.err;
  ASSERT_TRUE(fs::exists(killed / "checkpoints")) << "no checkpoint before the kill";
  EXPECT_LT(CountLines(ReadFile((killed / "progress.csv").string())),
            CountLines(ReadFile((reference / "progress.csv").string())));
  const RunResult resumed =
      RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(120));
  ASSERT_TRUE(resumed.Exited() && resumed.exit_code == 0) << resumed.Describe() << resumed.err;
  ExpectSameRunFiles(reference, killed);
  // timing.csv (wall-clock) has one row per iteration in both
  EXPECT_EQ(CountLines(ReadFile((killed / "timing.csv").string())),
            CountLines(ReadFile((reference / "timing.csv").string())));
}

TEST(TrainCommand, PpoResumesExactlyAfterSigkillInsideARollout) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // Step 4002 is inside iteration 8 (3584 < 4002 < 4096); the last checkpoint is at 3072, and
  // iteration 7's rows (3584) and Pendulum episodes were written after it.
  ExpectPpoResumeAfterKillIsExact("Pendulum-v1", false, 4001, "ppo_pendulum");
}

TEST(TrainCommand, PpoResumesExactlyAfterSigkillAtAnIterationBoundary) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // Right after iteration 5's rows (step 2560), between the checkpoints at 1536 and 3072; CartPole:
  // discrete actions, terminations, no normalisation.
  ExpectPpoResumeAfterKillIsExact("CartPole-v1", false, 2560, "ppo_cartpole");
}

TEST(TrainCommand, PpoWithMnemoResumesExactlyAfterSigkill) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  ExpectPpoResumeAfterKillIsExact("Pendulum-v1", true, 5000, "ppo_pendulum_mnemo");
  ExpectPpoResumeAfterKillIsExact("CartPole-v1", true, 3333, "ppo_cartpole_mnemo");
}

TEST(TrainCommand, PpoKilledFromOutsideAtAnyMomentResumesExactly) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // 48 iterations (a few hundred ms), so that most kills land inside the run
  const std::string kLong = "24576";
  const fs::path reference = FreshDir("ppo_outside_reference");
  const RunResult full =
      RunMnemo(PpoShortRun("Pendulum-v1", true, reference, kLong), RunOptions().Timeout(120));
  ASSERT_TRUE(full.Exited() && full.exit_code == 0) << full.Describe() << full.err;
  for (double seconds : {0.002, 0.03, 0.1, 0.25}) {
    const fs::path killed = FreshDir("ppo_outside_killed");
    RunOptions kill = RunOptions().Timeout(seconds);
    kill.timeout_signal = SIGKILL;
    const RunResult first = RunMnemo(PpoShortRun("Pendulum-v1", true, killed, kLong), kill);
    ASSERT_TRUE(first.started);
    if (!fs::exists(killed / "config.yaml")) {
      const RunResult again =
          RunMnemo(PpoShortRun("Pendulum-v1", true, killed, kLong), RunOptions().Timeout(120));
      ASSERT_TRUE(again.Exited() && again.exit_code == 0) << again.Describe() << again.err;
      ExpectSameRunFiles(reference, killed);
      continue;
    }
    const RunResult resumed =
        RunMnemo({"train", "--resume", killed.string(), "--quiet"}, RunOptions().Timeout(120));
    ASSERT_TRUE(resumed.Exited() && resumed.exit_code == 0)
        << "killed after " << seconds << " s: " << resumed.Describe() << resumed.err;
    ExpectSameRunFiles(reference, killed);
  }
}

// The vector env's thread count changes nothing but the speed.
TEST(TrainCommand, PpoRunsAreIdenticalForAnyThreadCount) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path one = FreshDir("ppo_threads_1");
  const fs::path two = FreshDir("ppo_threads_2");
  std::vector<std::string> a = PpoShortRun("Pendulum-v1", false, one);
  std::vector<std::string> b = PpoShortRun("Pendulum-v1", false, two);
  b.insert(b.end() - 2, {"--set", "train.num_threads=2"});
  const RunResult ra = RunMnemo(a, RunOptions().Timeout(120));
  const RunResult rb = RunMnemo(b, RunOptions().Timeout(120));
  ASSERT_TRUE(ra.Exited() && ra.exit_code == 0) << ra.Describe() << ra.err;
  ASSERT_TRUE(rb.Exited() && rb.exit_code == 0) << rb.Describe() << rb.err;
  EXPECT_NE(ReadFile((two / "config.yaml").string()).find("num_threads: 2"), std::string::npos);
  for (const char* f : {"progress.csv", "episodes.csv", "eval.csv"})
    EXPECT_EQ(ReadFile((one / f).string()), ReadFile((two / f).string())) << f << " differs";
}

// `mnemo eval` on a PPO run: the deterministic policy with the checkpoint's frozen statistics
// reproduces the run's own final evaluation (same episodes: the run's eval seeds).
TEST(TrainCommand, PpoEvalReproducesTheFinalEvaluation) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("ppo_eval");
  const RunResult run = RunMnemo(PpoShortRun("Pendulum-v1", false, out), RunOptions().Timeout(120));
  ASSERT_TRUE(run.Exited() && run.exit_code == 0) << run.Describe() << run.err;
  const RunResult e = RunMnemo({"eval", out.string(), "--episodes", "2"}, RunOptions().Timeout(60));
  ASSERT_TRUE(e.Exited() && e.exit_code == 0) << e.Describe() << e.err;
  const std::string eval_csv = ReadFile((out / "eval.csv").string());
  std::istringstream rows(eval_csv);
  std::string line, last;
  while (std::getline(rows, line))
    if (!line.empty()) last = line;
  ASSERT_EQ(last.rfind("6144,", 0), 0u) << last;
  const double run_mean = std::stod(last.substr(5, last.find(',', 5) - 5));
  const std::smatch m = [&] {
    std::smatch match;
    static const std::regex re("mean return (-?[0-9.e+-]+)");
    std::regex_search(e.out, match, re);
    return match;
  }();
  ASSERT_FALSE(m.empty()) << e.out;
  // the mean is printed with 2 decimals: it agrees to within the rounding, 0.005
  EXPECT_NEAR(std::stod(m[1].str()), run_mean, 0.0051) << e.out;
}

TEST(TrainCommand, PpoBadConfigurationsAreRefusedBeforeTraining) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const fs::path out = FreshDir("ppo_refused");
  const std::string o = out.string();
  // 2 x 256 = 512 columns: 3 minibatches do not divide them
  ExpectRefused({"train", "--algo", "ppo", "--env", "Pendulum-v1", "--set", "ppo.num_envs=2",
                 "--set", "ppo.num_steps=256", "--set", "ppo.num_minibatches=3", "--out", o},
                "ppo.num_minibatches", out);
  ExpectRefused({"train", "--algo", "ppo", "--env", "CartPole-v1", "--steps", "100", "--out", o},
                "train.total_steps", out);
  ExpectRefused({"train", "--algo", "ppo", "--env", "CartPole-v1", "--set", "train.num_threads=0",
                 "--out", o},
                "train.num_threads", out);
  ExpectRefused(
      {"train", "--algo", "ppo", "--env", "CartPole-v1", "--set", "ppo.gamma=1.5", "--out", o},
      "1.5", out);
  ExpectRefused(
      {"train", "--algo", "ppo", "--env", "CartPole-v1", "--set", "ppo.preset=zoo", "--out", o},
      "ppo.preset", out);
  ExpectRefused({"train", "--algo", "ddpg", "--env", "CartPole-v1", "--out", o}, "Discrete", out);
}

}  // namespace
