// The runner's pieces that need no process (experiments/runner.h): --only, cell.json, atomic
// writes; and the plans (experiments/plan.h): the Slurm array and the GNU parallel list hold
// every cell once, with its resources, each task selecting exactly its cell.
#include "experiments/runner.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "experiments/plan.h"
#include "experiments/suite.h"

namespace mnemo::experiments {
namespace {

namespace fs = std::filesystem;

const char* kRunnerSuite = R"(
name: mixed
seeds: [123, 321]
resources: {cpus: 1, mem: 2G, time: "00:30:00"}
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 100
  - algo: ppo
    envs: [MinAtar/Breakout-v1, CartPole-v1]
    steps: 100
    resources: {cpus: 2, mem: 4096M, time: "1-00:00:00"}
)";

PlanOptions RunnerPlanOptions() {
  PlanOptions o;
  o.suite_path = "/data/suite's dir/mixed.yaml";  // a quote and a space, to test the quoting
  o.out_dir = "/scratch/out";
  o.mnemo_binary = "/opt/mnemo/bin/mnemo";
  return o;
}

TEST(Runner, OnlySelectsByRegexAndRefusesEmptyOrBadSelections) {
  const std::vector<Cell> cells = SuiteCells(ParseSuite(kRunnerSuite, "s.yaml"));
  EXPECT_EQ(SelectCells(cells, "").size(), cells.size());
  const std::vector<Cell> mnemo = SelectCells(cells, R"(\+mnemo__)");
  EXPECT_EQ(mnemo.size(), cells.size() / 2);
  for (const Cell& c : mnemo) EXPECT_TRUE(c.mnemo) << c.id;
  EXPECT_THROW(SelectCells(cells, "^sac"), InvalidArgument);
  try {
    SelectCells(cells, "([");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("--only: not a regular expression (got (["),
              std::string::npos);
  }
}

// ids hold '+', '.' and '-': the exact expression must select its cell and no other.
TEST(Runner, ExactIdRegexSelectsExactlyItsCell) {
  const std::vector<Cell> cells = SuiteCells(ParseSuite(kRunnerSuite, "s.yaml"));
  for (const Cell& c : cells) {
    const std::vector<Cell> one = SelectCells(cells, ExactIdRegex(c.id));
    ASSERT_EQ(one.size(), 1u) << ExactIdRegex(c.id);
    EXPECT_EQ(one[0].id, c.id);
  }
  // The naive "^id$" would not even match a + Mnemo cell ('+' is a quantifier).
  const std::regex naive("^td3+mnemo__Pendulum-v1__s123$");
  EXPECT_FALSE(std::regex_search(std::string("td3+mnemo__Pendulum-v1__s123"), naive));
}

TEST(Runner, CellRecordRoundTripsThroughItsJson) {
  const fs::path dir =
      fs::temp_directory_path() / ("mnemo-runner-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / "cell.json";
  EXPECT_FALSE(ReadCellRecord(path).has_value());
  CellRecord r{"failed", 12.25, 3, 2};
  WriteFileAtomically(path, CellRecordJson(r));
  const auto back = ReadCellRecord(path);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->status, "failed");
  EXPECT_DOUBLE_EQ(back->wall_seconds, 12.25);
  EXPECT_EQ(back->attempts, 3);
  EXPECT_EQ(back->exit_code, 2);
  // No temporary left beside it.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  // A record edited into nonsense runs the cell again (resuming is always safe).
  WriteFileAtomically(path, "{\"status\": \"finished?\"}");
  EXPECT_EQ(ReadCellRecord(path)->status, "running");
  fs::remove_all(dir);
}

TEST(Runner, OptionsValidateNamesTheField) {
  RunnerOptions o;
  o.out_dir = (std::filesystem::temp_directory_path() / "mnemo-runner-unused").string();
  o.mnemo_binary = "/bin/sh";
  EXPECT_NO_THROW(o.Validate());
  o.jobs = 0;
  try {
    o.Validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("--jobs: must be >= 1 (got 0)"), std::string::npos);
  }
  o.jobs = 1;
  o.mnemo_binary = "/nonexistent/mnemo";
  EXPECT_THROW(o.Validate(), InvalidArgument);
}

TEST(Plan, SlurmTimeAndMemoryUnits) {
  EXPECT_EQ(SlurmTimeSeconds("30"), 30 * 60);  // bare minutes
  EXPECT_EQ(SlurmTimeSeconds("05:30"), 5 * 60 + 30);
  EXPECT_EQ(SlurmTimeSeconds("01:02:03"), 3723);
  EXPECT_EQ(SlurmTimeSeconds("2-00:00:00"), 2 * 86400);
  EXPECT_EQ(SlurmTimeSeconds("1-12"), 86400 + 12 * 3600);
  EXPECT_EQ(SlurmMemMiB("2G"), 2048);
  EXPECT_EQ(SlurmMemMiB("4096M"), 4096);
  EXPECT_EQ(SlurmMemMiB("512"), 512);
  EXPECT_THROW(SlurmMemMiB("2GB"), InvalidArgument);
}

TEST(Plan, ShellQuoteSurvivesSingleQuotes) {
  EXPECT_EQ(ShellQuote("a b"), "'a b'");
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
}

// The Slurm script: the array has one task per cell, CELLS[i] names each cell once, each with
// its own resources; the header asks for the largest; every task runs its exact cell.
TEST(Plan, SlurmArrayHasOneTaskPerCellWithItsResources) {
  const Suite suite = ParseSuite(kRunnerSuite, "s.yaml");
  const std::vector<Cell> cells = SuiteCells(suite);
  const std::string script = PlanSlurm(suite, cells, RunnerPlanOptions());
  EXPECT_EQ(script.rfind("#!/bin/bash\n", 0), 0u);

  std::smatch m;
  ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(#SBATCH --array=0-(\d+)\n)")));
  EXPECT_EQ(std::stoul(m[1].str()) + 1, cells.size());

  // CELLS[i]='<id>' ONLY[i]='<regex>'  # cpus=.. mem=.. time=..
  const std::regex row(
      R"(^CELLS\[(\d+)\]='([^']+)' ONLY\[(\d+)\]='([^']+)'  # cpus=(\d+) mem=(\S+) time=(\S+)$)");
  std::map<std::size_t, std::string> by_index;
  std::istringstream lines(script);
  std::string line;
  std::map<std::string, Resources> requested;
  while (std::getline(lines, line)) {
    if (!std::regex_match(line, m, row)) continue;
    const std::size_t i = std::stoul(m[1].str());
    EXPECT_EQ(m[1].str(), m[3].str());
    EXPECT_TRUE(by_index.emplace(i, m[2].str()).second) << "index " << i << " twice";
    EXPECT_EQ(m[4].str(), ExactIdRegex(m[2].str()));
    requested[m[2].str()] = Resources{std::stoi(m[5].str()), m[6].str(), m[7].str()};
  }
  ASSERT_EQ(by_index.size(), cells.size());
  std::set<std::string> ids;
  for (const auto& [i, id] : by_index) {
    EXPECT_LT(i, cells.size());
    ids.insert(id);
  }
  for (const Cell& c : cells) {
    EXPECT_TRUE(ids.count(c.id)) << c.id << " missing";
    ASSERT_TRUE(requested.count(c.id));
    EXPECT_EQ(requested[c.id].cpus, c.resources.cpus);
    EXPECT_EQ(requested[c.id].mem, c.resources.mem);
    EXPECT_EQ(requested[c.id].time, c.resources.time);
  }
  // The header: the largest request (ppo's cpus 2, 4096M, 1 day), requeue, the signal.
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=2\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --mem=4096M\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --time=1-00:00:00\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --requeue\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --signal=B:USR1@300\n"), std::string::npos);
  EXPECT_NE(script.find("scontrol requeue"), std::string::npos);
  // Two resource groups: one sbatch line each, covering every index once.
  const std::regex group(
      R"(#   sbatch --array=([0-9,-]+) --cpus-per-task=(\d+) --mem=(\S+) --time=(\S+) )");
  std::set<std::size_t> covered;
  int groups = 0;
  for (auto it = std::sregex_iterator(script.begin(), script.end(), group);
       it != std::sregex_iterator(); ++it, ++groups) {
    std::istringstream list((*it)[1].str());
    std::vector<std::size_t> indices;  // "a-b" ranges and single indices
    for (std::string part; std::getline(list, part, ',');) {
      const auto dash = part.find('-');
      const std::size_t lo = std::stoul(part.substr(0, dash));
      const std::size_t hi = dash == std::string::npos ? lo : std::stoul(part.substr(dash + 1));
      ASSERT_LE(lo, hi) << part;
      for (std::size_t i = lo; i <= hi; ++i) indices.push_back(i);
    }
    for (const std::size_t i : indices) {
      EXPECT_TRUE(covered.insert(i).second);
      // The group's resources are its cells'.
      const Cell& c = *std::find_if(cells.begin(), cells.end(),
                                    [&](const Cell& x) { return x.id == by_index[i]; });
      EXPECT_EQ((*it)[2].str(), std::to_string(c.resources.cpus));
      EXPECT_EQ((*it)[3].str(), c.resources.mem);
      EXPECT_EQ((*it)[4].str(), c.resources.time);
    }
  }
  EXPECT_EQ(groups, 2);
  // The td3 cells come first (indices 0-3), then the ppo ones (4-11): ranges, not lists.
  EXPECT_NE(script.find("#   sbatch --array=0-3 --cpus-per-task=1"), std::string::npos) << script;
  EXPECT_NE(script.find("#   sbatch --array=4-11 --cpus-per-task=2"), std::string::npos) << script;
  EXPECT_EQ(covered.size(), cells.size());
  // The task's command.
  EXPECT_NE(script.find("SUITE='/data/suite'\\''s dir/mixed.yaml'"), std::string::npos);
  EXPECT_NE(script.find("\"$MNEMO\" experiment run \"$SUITE\" --out \"$OUT\" --only "
                        "\"${ONLY[$TASK]}\" --jobs 1"),
            std::string::npos);
}

TEST(Plan, SlurmWithEqualResourcesHasNoGroupLines) {
  const Suite suite = ParseSuite(
      "name: eq\nseeds: [1]\nentries:\n  - {algo: td3, envs: [Pendulum-v1], steps: 5}\n", "s");
  const std::string script = PlanSlurm(suite, SuiteCells(suite), RunnerPlanOptions());
  EXPECT_EQ(script.find("#   sbatch --array="), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --array=0-1\n"), std::string::npos);
}

TEST(Plan, ParallelListHasOneCommandPerCell) {
  const Suite suite = ParseSuite(kRunnerSuite, "s.yaml");
  const std::vector<Cell> cells = SuiteCells(suite);
  const std::string list = PlanParallel(cells, RunnerPlanOptions());
  std::istringstream in(list);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    EXPECT_EQ(lines[i],
              "'/opt/mnemo/bin/mnemo' experiment run '/data/suite'\\''s dir/mixed.yaml' "
              "--out '/scratch/out' --only '" +
                  ExactIdRegex(cells[i].id) + "' --jobs 1");
  }
}

TEST(Plan, RelativePathsAreRefused) {
  PlanOptions o = RunnerPlanOptions();
  o.out_dir = "out";
  try {
    o.Validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("--out: must be an absolute path (got out)"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace mnemo::experiments
