// `mnemo experiment report` run as a process on a copy of the committed fixture result folder
// (tests/data/experiment_report/results): the report it writes, where it writes it, and the
// refusals that name the bad file.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace {

namespace fs = std::filesystem;
using mnemo::clitest::Contains;
using mnemo::clitest::ReadFile;
using mnemo::clitest::RunMnemo;
using mnemo::clitest::RunResult;
using mnemo::clitest::TempDir;

const fs::path kExpReportData = fs::path(MNEMO_SOURCE_DIR) / "tests/data/experiment_report";

// A writable copy of the fixture results under `dir`.
fs::path ExpReportCopyFixture(const TempDir& dir) {
  const fs::path copy = fs::path(dir.path()) / "results";
  fs::copy(kExpReportData / "results", copy, fs::copy_options::recursive);
  return copy;
}

TEST(ExperimentReportCommand, WritesTheCommittedReportFromTheFixture) {
  if (!fs::exists(mnemo::clitest::MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is not built");
  TempDir dir("exp-report");
  const fs::path results = ExpReportCopyFixture(dir);
  const fs::path out = fs::path(dir.path()) / "report";
  const RunResult r = RunMnemo({"experiment", "report", results.string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_TRUE(Contains(r.out, "REPORT.md")) << r.out;
  EXPECT_TRUE(Contains(r.out, "13 cells, 12 done, 2 tasks, 4 figures")) << r.out;
  EXPECT_EQ(ReadFile((out / "REPORT.md").string()),
            ReadFile((kExpReportData / "expected/REPORT.md").string()));
  for (const char* f : {"summary.csv", "stats.csv", "figures/curve_td3_Hopper-v5.svg"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Without --out the report goes into the (first) result folder; --quiet prints nothing.
  const RunResult q = RunMnemo({"experiment", "report", results.string(), "--quiet"});
  ASSERT_EQ(q.exit_code, 0) << q.Describe();
  EXPECT_EQ(q.out, "");
  EXPECT_EQ(ReadFile((results / "REPORT.md").string()), ReadFile((out / "REPORT.md").string()));
}

TEST(ExperimentReportCommand, MissingManifestIsAnErrorNamingIt) {
  if (!fs::exists(mnemo::clitest::MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is not built");
  TempDir dir("exp-report-empty");
  const RunResult r = RunMnemo({"experiment", "report", dir.path()});
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_TRUE(Contains(r.err, dir.path() + "/manifest.json: missing")) << r.err;
  EXPECT_FALSE(fs::exists(fs::path(dir.path()) / "REPORT.md"));
}

TEST(ExperimentReportCommand, DoneCellWithoutEvalCsvIsAnErrorNamingTheFile) {
  if (!fs::exists(mnemo::clitest::MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is not built");
  TempDir dir("exp-report-noeval");
  const fs::path results = ExpReportCopyFixture(dir);
  const fs::path eval = results / "cells/td3-Hopper-v5-mnemo-s321/eval.csv";
  fs::remove(eval);
  const RunResult r = RunMnemo({"experiment", "report", results.string()});
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_TRUE(Contains(r.err, eval.string() + ": missing")) << r.err;
  EXPECT_FALSE(fs::exists(results / "REPORT.md"));
}

TEST(ExperimentReportCommand, NeedsAFolder) {
  if (!fs::exists(mnemo::clitest::MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is not built");
  const RunResult r = RunMnemo({"experiment", "report"});
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_TRUE(Contains(r.err, "DIR")) << r.err;
}

}  // namespace
