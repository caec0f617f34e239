// `mnemo experiment run` and `plan` through the real binary: a suite killed mid-way (SIGTERM to
// the runner's process group) resumes and ends with the very files of an uninterrupted run (the
// training runs are deterministic); a third run does nothing and changes nothing; a changed suite
// and bad suites are refused; a failed cell does not stop the others; the plans hold every cell
// and their commands run it.
//
// The shipped smoke suite is what the Release run uses (it is the CI's end-to-end proof); under
// AddressSanitizer (~10x slower) the same checks run on a two-cell suite of the same shape.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"

namespace mnemo::clitest {
namespace {

namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kExpRunSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kExpRunSanitized = true;
#else
constexpr bool kExpRunSanitized = false;
#endif
#else
constexpr bool kExpRunSanitized = false;
#endif

const char* kExpRunTinySuite = R"(name: tiny
seeds: [7]
protocol: {eval_every: 300, eval_episodes: 2, checkpoint_every: 200}
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 1000
    set: {td3.learning_starts: 200}
)";

std::string ExpRunSmokeSuite() {
  return std::string(MNEMO_SOURCE_DIR) + "/experiments/suites/smoke.yaml";
}

// The cell directories under OUT/cells.
std::vector<fs::path> ExpRunCells(const std::string& out) {
  std::vector<fs::path> cells;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(out) / "cells", ec))
    cells.push_back(e.path());
  std::sort(cells.begin(), cells.end());
  return cells;
}

// "status" of a cell.json ("" if none).
std::string ExpRunStatus(const fs::path& cell) {
  const std::string text = ReadFile((cell / "cell.json").string());
  std::smatch m;
  if (std::regex_search(text, m, std::regex(R"re("status": "([a-z]+)")re"))) return m[1].str();
  return "";
}

int ExpRunAttempts(const fs::path& cell) {
  const std::string text = ReadFile((cell / "cell.json").string());
  std::smatch m;
  if (std::regex_search(text, m, std::regex(R"re("attempts": ([0-9]+))re")))
    return std::stoi(m[1].str());
  return 0;
}

// True once some cell has a checkpoint while no cell is done: a cell is mid-way.
bool ExpRunSomeCellMidway(const std::string& out) {
  bool checkpoint = false;
  for (const fs::path& cell : ExpRunCells(out)) {
    if (ExpRunStatus(cell) == "done") return false;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(cell / "checkpoints", ec))
      if (e.path().filename().string().rfind("ckpt-", 0) == 0) checkpoint = true;
  }
  return checkpoint;
}

TEST(ExperimentRun, KilledSuiteResumesToTheFilesOfAnUninterruptedRun) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir tmp("exprun");
  std::string suite = ExpRunSmokeSuite();
  if (kExpRunSanitized) {
    suite = tmp / "tiny.yaml";
    WriteFile(suite, kExpRunTinySuite);
  }
  const double timeout = kExpRunSanitized ? 240 : 120;

  // A: uninterrupted.
  const RunResult a = RunMnemo({"experiment", "run", suite, "--out", tmp / "a", "--jobs", "2"},
                               RunOptions().Timeout(timeout));
  ASSERT_EQ(a.exit_code, 0) << a.Describe();
  const std::vector<fs::path> cells_a = ExpRunCells(tmp / "a");
  ASSERT_FALSE(cells_a.empty());
  for (const fs::path& c : cells_a) EXPECT_EQ(ExpRunStatus(c), "done") << c;
  EXPECT_TRUE(fs::exists(tmp / "a/manifest.json"));
  EXPECT_EQ(ReadFile(tmp / "a/suite.yaml"), ReadFile(suite));  // the suite as run

  // B: SIGTERM to the runner's process group once a cell is mid-way.
  const std::string b_out = tmp / "b";
  RunOptions interrupt = RunOptions().Timeout(timeout);
  interrupt.interrupt_when = [&]() { return ExpRunSomeCellMidway(b_out); };
  interrupt.interrupt_signal = SIGTERM;
  const RunResult b1 =
      RunMnemo({"experiment", "run", suite, "--out", b_out, "--jobs", "2"}, interrupt);
  ASSERT_TRUE(b1.interrupted) << b1.Describe();
  EXPECT_EQ(b1.exit_code, 128 + SIGTERM) << b1.Describe();
  EXPECT_TRUE(Contains(b1.err, "Run the same command again to resume")) << b1.err;
  int unfinished = 0;
  for (const fs::path& c : ExpRunCells(b_out)) unfinished += ExpRunStatus(c) != "done";
  EXPECT_GT(unfinished, 0);

  // B again: resumes and finishes.
  const RunResult b2 = RunMnemo({"experiment", "run", suite, "--out", b_out, "--jobs", "2"},
                                RunOptions().Timeout(timeout));
  ASSERT_EQ(b2.exit_code, 0) << b2.Describe();
  const std::vector<fs::path> cells_b = ExpRunCells(b_out);
  ASSERT_EQ(cells_b.size(), cells_a.size());
  int resumed = 0;
  for (std::size_t i = 0; i < cells_b.size(); ++i) {
    SCOPED_TRACE(cells_b[i].string());
    EXPECT_EQ(cells_b[i].filename(), cells_a[i].filename());
    EXPECT_EQ(ExpRunStatus(cells_b[i]), "done");
    // A cell stopped after its config.yaml continues with --resume (one stopped before it
    // starts afresh: it never started).
    if (Contains(ReadFile((cells_b[i] / "train.log").string()), "mnemo train --resume")) {
      ++resumed;
      EXPECT_EQ(ExpRunAttempts(cells_b[i]), 2);
    }
    // The run files of a resumed run are those of the uninterrupted one, byte for byte.
    for (const char* f : {"config.yaml", "progress.csv", "episodes.csv", "eval.csv"}) {
      const std::string want = ReadFile((cells_a[i] / f).string());
      EXPECT_FALSE(want.empty()) << f;
      EXPECT_EQ(ReadFile((cells_b[i] / f).string()), want) << f << " differs";
    }
  }
  EXPECT_GT(resumed, 0) << "no cell was interrupted mid-way and resumed";

  // A third run: nothing to do, nothing written.
  const auto before = Snapshot(b_out);
  const RunResult b3 = RunMnemo({"experiment", "run", suite, "--out", b_out, "--jobs", "2"},
                                RunOptions().Timeout(30));
  EXPECT_EQ(b3.exit_code, 0) << b3.Describe();
  EXPECT_TRUE(Contains(b3.err, "nothing to do")) << b3.err;
  EXPECT_TRUE(Changed(before, Snapshot(b_out)).empty());
  EXPECT_FALSE(HasSanitizerReport(a.err + b1.err + b2.err + b3.err));
}

// A one-cell PPO suite (one iteration, ~0.1 s) for the checks that need a run but not a resume.
std::string ExpRunPpoSuite(const std::string& name, int steps) {
  return "name: " + name +
         "\nseeds: [3]\nentries:\n  - algo: ppo\n    envs: [Pendulum-v1]\n    steps: " +
         std::to_string(steps) + "\n    mnemo: [false]\n";
}

TEST(ExperimentRun, ChangedSuiteInTheSameOutIsRefusedNamingTheDifference) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir tmp("exprun-frozen");
  WriteFile(tmp / "s.yaml", ExpRunPpoSuite("frozen", 4096));
  const RunResult first = RunMnemo({"experiment", "run", tmp / "s.yaml", "--out", tmp / "out"},
                                   RunOptions().Timeout(60));
  ASSERT_EQ(first.exit_code, 0) << first.Describe();
  WriteFile(tmp / "s.yaml", ExpRunPpoSuite("frozen", 8192));
  const auto before = Snapshot(tmp / "out");
  const RunResult second = RunMnemo({"experiment", "run", tmp / "s.yaml", "--out", tmp / "out"},
                                    RunOptions().Timeout(60));
  EXPECT_EQ(second.exit_code, 2) << second.Describe();
  EXPECT_TRUE(Contains(second.err, "holds another suite")) << second.err;
  EXPECT_TRUE(Contains(second.err, "cell ppo__Pendulum-v1__s3")) << second.err;
  EXPECT_TRUE(Contains(second.err, "--steps 4096")) << second.err;
  EXPECT_TRUE(Contains(second.err, "--steps 8192")) << second.err;
  EXPECT_TRUE(Changed(before, Snapshot(tmp / "out")).empty());
  // The frozen copy itself continues (here: nothing to do).
  const RunResult frozen =
      RunMnemo({"experiment", "run", tmp / "out/suite.yaml", "--out", tmp / "out"},
               RunOptions().Timeout(60));
  EXPECT_EQ(frozen.exit_code, 0) << frozen.Describe();
  EXPECT_TRUE(Contains(frozen.err, "nothing to do")) << frozen.err;
}

TEST(ExperimentRun, BadSuitesAreRefusedBeforeAnythingRuns) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir tmp("exprun-bad");
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases = {
      {"name: b\nentries:\n  - {algo: td3, envs: [Pendulum-v9], steps: 10}\n",
       "entries[0].envs[0]: unknown env id (got Pendulum-v9; did you mean Pendulum-v1?"},
      {"name: b\nentries:\n  - {algo: sac, envs: [Pendulum-v1], steps: 10}\n",
       "entries[0].algo: unknown algorithm (got sac)"},
      {"name: b\nentriez: []\n", "entriez: unknown key"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string file = tmp / ("bad" + std::to_string(i) + ".yaml");
    WriteFile(file, cases[i].text);
    const std::string out = tmp / ("out" + std::to_string(i));
    const RunResult r =
        RunMnemo({"experiment", "run", file, "--out", out}, RunOptions().Timeout(30));
    EXPECT_EQ(r.exit_code, 2) << r.Describe();
    EXPECT_TRUE(Contains(r.err, cases[i].message)) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "a refused suite wrote " << out;
  }
  // --jobs 0 and a regex that selects nothing.
  WriteFile(tmp / "ok.yaml", ExpRunPpoSuite("ok", 4096));
  const RunResult jobs = RunMnemo(
      {"experiment", "run", tmp / "ok.yaml", "--out", tmp / "o", "--jobs", "0"}, RunOptions());
  EXPECT_EQ(jobs.exit_code, 2);
  EXPECT_TRUE(Contains(jobs.err, "--jobs: must be >= 1 (got 0)")) << jobs.err;
  const RunResult only = RunMnemo(
      {"experiment", "run", tmp / "ok.yaml", "--out", tmp / "o", "--only", "^sac"}, RunOptions());
  EXPECT_EQ(only.exit_code, 2);
  EXPECT_TRUE(Contains(only.err, "--only: selects no cell (got ^sac)")) << only.err;
  // A non-empty directory that is no suite's output.
  fs::create_directories(tmp / "busy");
  WriteFile(tmp / "busy/mine.txt", "x");
  const RunResult busy =
      RunMnemo({"experiment", "run", tmp / "ok.yaml", "--out", tmp / "busy"}, RunOptions());
  EXPECT_EQ(busy.exit_code, 2);
  EXPECT_TRUE(Contains(busy.err, "is not empty and holds no suite.yaml")) << busy.err;
}

// DDPG on a Discrete task is refused by the cell's own `mnemo train`: the cell fails, is
// reported with train's message, and the other cell still runs; the exit status is 1.
TEST(ExperimentRun, FailedCellIsReportedAndTheOthersGoOn) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir tmp("exprun-fail");
  WriteFile(tmp / "s.yaml", R"(name: f
seeds: [3]
entries:
  - {algo: ddpg, envs: [CartPole-v1], steps: 100, set: {ddpg.learning_starts: 10}, mnemo: [false]}
  - {algo: ppo, envs: [Pendulum-v1], steps: 4096, mnemo: [false]}
)");
  const RunResult r =
      RunMnemo({"experiment", "run", tmp / "s.yaml", "--out", tmp / "out", "--jobs", "1"},
               RunOptions().Timeout(60));
  EXPECT_EQ(r.exit_code, 1) << r.Describe();
  EXPECT_TRUE(Contains(r.err, "FAILED   ddpg__CartPole-v1__s3 (exit 2)")) << r.err;
  // train's own reason, quoted.
  EXPECT_TRUE(Contains(r.err, "ddpg needs a continuous (Box) action space")) << r.err;
  EXPECT_EQ(ExpRunStatus(tmp / "out/cells/ddpg__CartPole-v1__s3"), "failed");
  EXPECT_EQ(ExpRunStatus(tmp / "out/cells/ppo__Pendulum-v1__s3"), "done");
  EXPECT_TRUE(
      Contains(ReadFile(tmp / "out/cells/ddpg__CartPole-v1__s3/cell.json"), "\"exit_code\": 2"));
}

std::vector<std::string> ExpRunLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(ExperimentPlan, SlurmAndParallelHoldEveryCellOnceAndTheCommandRunsIt) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir tmp("exprun-plan");
  const std::string suite = ExpRunSmokeSuite();
  const RunResult parallel = RunMnemo({"experiment", "plan", suite, "--out", tmp / "out", "--emit",
                                       "parallel", "--mnemo-binary", MnemoBinary()},
                                      RunOptions().Timeout(30));
  ASSERT_EQ(parallel.exit_code, 0) << parallel.Describe();
  const std::vector<std::string> jobs = ExpRunLines(parallel.out);
  // smoke: 2 entries × 1 env × 2 seeds × 2 arms.
  ASSERT_EQ(jobs.size(), 8u);
  std::set<std::string> ids;
  const std::regex only(R"(--only '\^([^']+)\$' --jobs 1$)");
  for (const std::string& line : jobs) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, only)) << line;
    std::string id = m[1].str();
    std::erase(id, '\\');
    EXPECT_TRUE(ids.insert(id).second) << id << " twice";
  }

  const RunResult slurm = RunMnemo({"experiment", "plan", suite, "--out", tmp / "out", "--emit",
                                    "slurm", "--output", tmp / "array.sbatch"},
                                   RunOptions().Timeout(30));
  ASSERT_EQ(slurm.exit_code, 0) << slurm.Describe();
  const std::string script = ReadFile(tmp / "array.sbatch");
  EXPECT_TRUE(Contains(script, "#SBATCH --array=0-7\n")) << script;
  EXPECT_TRUE(Contains(script, "#SBATCH --requeue\n"));
  EXPECT_TRUE(Contains(script, "#SBATCH --time=00:10:00\n"));  // smoke.yaml's resources
  EXPECT_TRUE(Contains(script, "#SBATCH --mem=1G\n"));
  std::set<std::string> slurm_ids;
  for (const std::string& line : ExpRunLines(script)) {
    std::smatch m;
    if (std::regex_search(line, m, std::regex(R"(^CELLS\[\d+\]='([^']+)')"))) {
      EXPECT_TRUE(slurm_ids.insert(m[1].str()).second);
    }
  }
  EXPECT_EQ(slurm_ids, ids);
  // bash accepts the script's syntax.
  const RunResult syntax = RunBinary("/bin/bash", {"-n", tmp / "array.sbatch"});
  EXPECT_EQ(syntax.exit_code, 0) << syntax.Describe();

  // One job line, run by sh, runs exactly its cell (a PPO one: a fraction of a second).
  const auto ppo = std::find_if(jobs.begin(), jobs.end(), [](const std::string& l) {
    return Contains(l, "'^ppo__Pendulum-v1__s123$'");
  });
  ASSERT_NE(ppo, jobs.end());
  const RunResult run = RunBinary("/bin/sh", {"-c", *ppo}, RunOptions().Timeout(60));
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  const std::vector<fs::path> cells = ExpRunCells(tmp / "out");
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].filename().string(), "ppo__Pendulum-v1__s123");
  EXPECT_EQ(ExpRunStatus(cells[0]), "done");
}

TEST(ExperimentPlan, RequiresAKnownEmitFormat) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const RunResult r = RunMnemo(
      {"experiment", "plan", ExpRunSmokeSuite(), "--out",
       (std::filesystem::temp_directory_path() / "mnemo-plan-unused").string(), "--emit", "pbs"},
      RunOptions());
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
}

}  // namespace
}  // namespace mnemo::clitest
