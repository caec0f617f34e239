// experiments/report.h: the committed fixture report regenerates byte for byte, the same folders
// give the same bytes in any order, the merge rules, the final-score and verdict rules, the
// overhead, the figures' curves, and the errors naming the bad file.
#include "experiments/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "experiments/stats.h"
#include "tests/support/testing.h"

namespace {

namespace ex = mnemo::experiments;
namespace fs = std::filesystem;

std::string ReportSlurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void ReportSpit(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

fs::path ReportTemp(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("mnemo_report_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Relative path → bytes of every file under `root`.
std::map<std::string, std::string> ReportTree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = ReportSlurp(e.path());
  return files;
}

// A CSV as rows of name → text.
std::vector<std::map<std::string, std::string>> ReportCsv(const fs::path& p) {
  std::istringstream in(ReportSlurp(p));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::istringstream h(line);
  for (std::string c; std::getline(h, c, ',');) names.push_back(c);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::istringstream r(line);
    std::size_t i = 0;
    for (std::string c; std::getline(r, c, ',') && i < names.size(); ++i) row[names[i]] = c;
    rows.push_back(row);
  }
  return rows;
}

int ReportCount(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
    ++n;
  return n;
}

struct ReportCellSpec {
  std::string algo, env;
  bool mnemo = false;
  int seed = 1;
  std::vector<double> evals;  // mean_return at steps 1000, 2000, ...
  double wall = 10.0;
  std::string status = "done";
  bool eval_file = true;
  std::string progress;  // progress.csv text ("" = none)
  std::string Id() const {
    return algo + "-" + env + (mnemo ? "-mnemo-s" : "-base-s") + std::to_string(seed);
  }
};

// Writes a result folder: the manifest lists every cell; the files of a cell are written only when
// `ran(cell)` holds.
template <class Ran>
void ReportWriteFolder(const fs::path& dir, const std::vector<ReportCellSpec>& cells, Ran ran) {
  nlohmann::json manifest;
  manifest["suite"] = "synthetic";
  manifest["cells"] = nlohmann::json::array();
  for (const ReportCellSpec& c : cells) {
    const std::string rel = "cells/" + c.Id();
    manifest["cells"].push_back({{"id", c.Id()},
                                 {"algo", c.algo},
                                 {"env", c.env},
                                 {"mnemo", c.mnemo},
                                 {"seed", c.seed},
                                 {"steps", 1000 * static_cast<int>(c.evals.size())},
                                 {"pair", c.algo + "|" + c.env},
                                 {"dir", rel}});
    if (!ran(c)) continue;
    nlohmann::json status = {
        {"status", c.status}, {"wall_seconds", c.wall}, {"attempts", 1}, {"exit_code", 0}};
    ReportSpit(dir / rel / "cell.json", status.dump() + "\n");
    if (c.eval_file) {
      std::string eval = "step,mean_return,std_return,min_return,max_return,mean_length,episodes\n";
      for (std::size_t i = 0; i < c.evals.size(); ++i)
        eval += std::to_string(1000 * (i + 1)) + "," + mnemo::FormatNumber(c.evals[i]) +
                ",0,0,0,10,2\n";
      ReportSpit(dir / rel / "eval.csv", eval);
    }
    if (!c.progress.empty()) ReportSpit(dir / rel / "progress.csv", c.progress);
  }
  ReportSpit(dir / "manifest.json", manifest.dump(1) + "\n");
}

void ReportWriteFolder(const fs::path& dir, const std::vector<ReportCellSpec>& cells) {
  ReportWriteFolder(dir, cells, [](const ReportCellSpec&) { return true; });
}

// Two tasks of TD3 and one of PPO, three seeds an arm, final evaluations around `base`/`twin`.
std::vector<ReportCellSpec> ReportThreeTasks() {
  std::vector<ReportCellSpec> cells;
  const std::vector<std::tuple<std::string, std::string, double, double>> tasks = {
      {"td3", "Hopper-v5", 100.0, 200.0},
      {"td3", "Pendulum-v1", -900.0, -700.0},
      {"ppo", "CartPole-v1", 300.0, 290.0}};
  for (const auto& [algo, env, base, twin] : tasks)
    for (bool mnemo : {false, true})
      for (int seed : {123, 321, 666}) {
        ReportCellSpec c;
        c.algo = algo;
        c.env = env;
        c.mnemo = mnemo;
        c.seed = seed;
        const double final = (mnemo ? twin : base) + (seed % 7);
        c.evals = {final / 2, final - 1, final, final + 1};
        c.wall = (mnemo ? 12.0 : 10.0) + seed % 3;
        cells.push_back(c);
      }
  return cells;
}

ex::ReportOptions ReportOptionsFor(std::vector<fs::path> inputs, const fs::path& out) {
  ex::ReportOptions o;
  o.inputs = std::move(inputs);
  o.out = out;
  o.bootstrap.resamples = 500;  // fast; the interval is still seeded
  return o;
}

const std::map<std::string, std::string>* ReportRow(
    const std::vector<std::map<std::string, std::string>>& rows,
    const std::string& column,
    const std::string& value) {
  for (const auto& r : rows)
    if (r.count(column) && r.at(column) == value) return &r;
  return nullptr;
}

TEST(ExperimentReport, CommittedReportRegeneratesByteForByte) {
  const fs::path data = fs::path(MNEMO_SOURCE_DIR) / "tests/data/experiment_report";
  const fs::path out = ReportTemp("committed");
  ex::ReportOptions options;
  options.inputs = {data / "results"};
  options.out = out;
  ex::WriteReport(options);
  const auto expected = ReportTree(data / "expected");
  const auto actual = ReportTree(out);
  ASSERT_FALSE(expected.empty());
  std::set<std::string> expected_names, actual_names;
  for (const auto& [name, bytes] : expected) expected_names.insert(name);
  for (const auto& [name, bytes] : actual) actual_names.insert(name);
  EXPECT_EQ(actual_names, expected_names);
  for (const auto& [name, bytes] : expected) {
    auto it = actual.find(name);
    if (it == actual.end()) continue;
    EXPECT_TRUE(it->second == bytes)
        << name << " differs from the committed tests/data/experiment_report/expected/" << name;
  }
}

TEST(ExperimentReport, SameFoldersGiveSameBytesInAnyOrder) {
  const std::vector<ReportCellSpec> cells = ReportThreeTasks();
  const fs::path root = ReportTemp("order");
  // A cluster split: both folders list every cell; each ran half of them.
  ReportWriteFolder(root / "a", cells, [](const ReportCellSpec& c) { return c.seed != 321; });
  ReportWriteFolder(root / "b", cells, [](const ReportCellSpec& c) { return c.seed == 321; });
  ReportWriteFolder(root / "all", cells);
  ex::WriteReport(ReportOptionsFor({root / "a", root / "b"}, root / "ab"));
  ex::WriteReport(ReportOptionsFor({root / "b", root / "a"}, root / "ba"));
  ex::WriteReport(ReportOptionsFor({root / "b", root / "a"}, root / "ba2"));
  ex::WriteReport(ReportOptionsFor({root / "all"}, root / "one"));
  EXPECT_EQ(ReportTree(root / "ab"), ReportTree(root / "ba"));
  EXPECT_EQ(ReportTree(root / "ba"), ReportTree(root / "ba2"));
  // Merged halves give the statistics of the whole.
  for (const char* f :
       {"stats.csv", "aggregate.csv", "curves.csv", "profile.csv", "diagnostics.csv"})
    EXPECT_EQ(ReportSlurp(root / "ab" / f), ReportSlurp(root / "one" / f)) << f;
  const auto summary = ReportCsv(root / "ab" / "summary.csv");
  EXPECT_EQ(summary.size(), cells.size());
  EXPECT_EQ(ReportRow(summary, "id", "td3-Hopper-v5-base-s321")->at("source"), "b");
  EXPECT_EQ(ReportRow(summary, "id", "td3-Hopper-v5-base-s123")->at("source"), "a");
}

TEST(ExperimentReport, FinalScoreIsTheMeanOfTheLastKEvaluations) {
  ReportCellSpec c;
  c.algo = "td3";
  c.env = "Hopper-v5";
  c.evals = {1, 2, 3, 10, 20, 30};
  const fs::path root = ReportTemp("final");
  ReportWriteFolder(root / "in", {c});
  for (auto [k, expected] : {std::pair{3, 20.0}, std::pair{1, 30.0}, std::pair{10, 11.0}}) {
    ex::ReportOptions o = ReportOptionsFor({root / "in"}, root / ("k" + std::to_string(k)));
    o.final_evaluations = k;
    ex::WriteReport(o);
    const auto rows = ReportCsv(root / ("k" + std::to_string(k)) / "summary.csv");
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_DOUBLE_EQ(std::stod(rows[0].at("final_score")), expected) << "K = " << k;
    EXPECT_EQ(rows[0].at("final_k"), std::to_string(std::min(k, 6)));
    EXPECT_NE(ReportSlurp(root / ("k" + std::to_string(k)) / "REPORT.md")
                  .find("last " + std::to_string(k) + " evaluations"),
              std::string::npos);
  }
}

TEST(ExperimentReport, VerdictNeedsTheIntervalAndWelchTogether) {
  auto pair = [](const std::string& env, std::vector<double> base, std::vector<double> twin) {
    std::vector<ReportCellSpec> cells;
    for (bool mnemo : {false, true}) {
      const std::vector<double>& finals = mnemo ? twin : base;
      for (std::size_t i = 0; i < finals.size(); ++i) {
        ReportCellSpec c;
        c.algo = "td3";
        c.env = env;
        c.mnemo = mnemo;
        c.seed = static_cast<int>(i);
        c.evals = {finals[i]};
        cells.push_back(c);
      }
    }
    return cells;
  };
  std::vector<ReportCellSpec> cells;
  for (auto part :
       {pair("Helps-v0", {1, 2, 3}, {10, 11, 12}), pair("Hurts-v0", {10, 11, 12}, {1, 2, 3}),
        pair("Overlap-v0", {1, 5, 9}, {2, 6, 8}),
        // separated (P = 1, its interval [1, 1]) but two noisy seeds: Welch's p > 0.05
        pair("Noisy-v0", {0, 9}, {10, 20})})
    cells.insert(cells.end(), part.begin(), part.end());
  const fs::path root = ReportTemp("verdict");
  ReportWriteFolder(root / "in", cells);
  ex::WriteReport(ReportOptionsFor({root / "in"}, root / "out"));
  const auto stats = ReportCsv(root / "out" / "stats.csv");
  EXPECT_EQ(ReportRow(stats, "env", "Helps-v0")->at("verdict"), "helps");
  EXPECT_EQ(ReportRow(stats, "env", "Hurts-v0")->at("verdict"), "hurts");
  EXPECT_EQ(ReportRow(stats, "env", "Overlap-v0")->at("verdict"), "no evidence at this budget");
  const auto* noisy = ReportRow(stats, "env", "Noisy-v0");
  EXPECT_EQ(noisy->at("poi_lo"), "1");
  EXPECT_GT(std::stod(noisy->at("welch_p")), 0.05);
  EXPECT_EQ(noisy->at("verdict"), "no evidence at this budget");
  // The Welch columns are the test of stats.h on the final scores.
  const ex::WelchResult w = ex::WelchTTest({10, 20}, {0, 9});
  EXPECT_NEAR(std::stod(noisy->at("welch_t")), w.t, 1e-8 * std::fabs(w.t));
  const std::string md = ReportSlurp(root / "out" / "REPORT.md");
  EXPECT_NE(md.find("Mnemo **helps** TD3 on Helps-v0"), std::string::npos);
  EXPECT_NE(md.find("Mnemo **hurts** TD3 on Hurts-v0"), std::string::npos);
  EXPECT_NE(md.find("TD3 on Noisy-v0 at 1000 steps: no evidence at this budget."),
            std::string::npos);
}

TEST(ExperimentReport, OverheadIsMnemoWallOverBaselineMinusOne) {
  const std::vector<ReportCellSpec> cells = ReportThreeTasks();
  const fs::path root = ReportTemp("overhead");
  ReportWriteFolder(root / "in", cells);
  ex::WriteReport(ReportOptionsFor({root / "in"}, root / "out"));
  double base = 0, twin = 0;
  for (const ReportCellSpec& c : cells)
    if (c.env == "Hopper-v5") (c.mnemo ? twin : base) += c.wall / 3.0;
  const auto stats = ReportCsv(root / "out" / "stats.csv");
  EXPECT_NEAR(std::stod(ReportRow(stats, "env", "Hopper-v5")->at("overhead")), twin / base - 1.0,
              1e-9);
  EXPECT_NE(ReportSlurp(root / "out" / "REPORT.md").find("10–20% (Mnemo-G)"), std::string::npos);
}

TEST(ExperimentReport, FiguresHaveTheExpectedCurves) {
  const fs::path root = ReportTemp("figures");
  ReportWriteFolder(root / "in", ReportThreeTasks());
  const ex::ReportSummary s = ex::WriteReport(ReportOptionsFor({root / "in"}, root / "out"));
  EXPECT_EQ(s.pairs, 3);
  EXPECT_EQ(s.figures.size(), 5u);  // 3 learning curves, the profile, the aggregate
  const std::string md = ReportSlurp(root / "out" / "REPORT.md");
  for (const fs::path& f : s.figures) {
    EXPECT_TRUE(fs::exists(f)) << f;
    EXPECT_NE(md.find("(figures/" + f.filename().string() + ")"), std::string::npos) << f;
  }
  const std::string curve = ReportSlurp(root / "out/figures/curve_td3_Hopper-v5.svg");
  EXPECT_EQ(ReportCount(curve, "<path class=\"curve\""), 2);  // baseline and +Mnemo
  EXPECT_EQ(ReportCount(curve, "<path class=\"band\""), 2);
  // Two algorithms: two curves each in the profile; the aggregate has both arms of each and of all.
  EXPECT_EQ(ReportCount(ReportSlurp(root / "out/figures/performance_profile.svg"),
                        "<path class=\"curve\""),
            4);
  EXPECT_EQ(
      ReportCount(ReportSlurp(root / "out/figures/aggregate_iqm.svg"), "<line class=\"interval\""),
      6);
  // The aggregate IQM is the IQM of the normalised scores: TD3+Mnemo beats TD3 on both tasks.
  const auto agg = ReportCsv(root / "out" / "aggregate.csv");
  EXPECT_EQ(ReportRow(agg, "group", "td3")->at("poi"), "1");
  EXPECT_EQ(ReportRow(agg, "group", "td3")->at("tasks"), "2");
}

TEST(ExperimentReport, DiagnosticsComeFromTheProgressColumns) {
  ReportCellSpec c;
  c.algo = "td3";
  c.env = "Hopper-v5";
  c.mnemo = true;
  c.evals = {1, 2};
  c.progress =
      "step,actor_loss,mnemo_beta,mnemo_fused_variance,mnemo_instantaneous_variance,mnemo_new_"
      "thing\n"
      "1000,1,0.2,1,4,7\n2000,1,0.4,3,4,9\n3000,1,,2,4,8\n";
  ReportCellSpec b = c;
  b.mnemo = false;
  b.progress = "step,actor_loss\n1000,1\n";
  const fs::path root = ReportTemp("diagnostics");
  ReportWriteFolder(root / "in", {b, c});
  ex::WriteReport(ReportOptionsFor({root / "in"}, root / "out"));
  const auto rows = ReportCsv(root / "out" / "diagnostics.csv");
  const auto* beta = ReportRow(rows, "column", "mnemo_beta");
  ASSERT_NE(beta, nullptr);
  EXPECT_EQ(beta->at("rows"), "2");  // the empty entry is not a value
  EXPECT_NEAR(std::stod(beta->at("mean")), 0.3, 1e-12);
  ASSERT_NE(ReportRow(rows, "column", "mnemo_new_thing"), nullptr);  // an unknown mnemo_* column
  const std::string md = ReportSlurp(root / "out" / "REPORT.md");
  // mean fused 2 / mean instantaneous 4
  EXPECT_NE(md.find("mean fused variance / mean instantaneous variance = 0.5 (fusion reduced"),
            std::string::npos);
  EXPECT_NE(md.find("**bias** of the fused action-gradient"), std::string::npos);
  EXPECT_NE(md.find("W2/KL to the alignment: no done Mnemo-π"), std::string::npos);
}

TEST(ExperimentReport, MergeRefusesConflictingDuplicatesAndKeepsIdenticalOnes) {
  const std::vector<ReportCellSpec> cells = ReportThreeTasks();
  const fs::path root = ReportTemp("merge");
  ReportWriteFolder(root / "a", cells);
  ReportWriteFolder(root / "same", cells);
  std::vector<ReportCellSpec> changed = cells;
  changed[0].evals.back() += 1.0;
  ReportWriteFolder(root / "other", changed);
  EXPECT_NO_THROW(ex::WriteReport(ReportOptionsFor({root / "a", root / "same"}, root / "out1")));
  try {
    ex::WriteReport(ReportOptionsFor({root / "a", root / "other"}, root / "out2"));
    ADD_FAILURE() << "a conflicting duplicate was merged";
  } catch (const mnemo::InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(cells[0].Id()), std::string::npos) << what;
    EXPECT_NE(what.find("eval.csv differs"), std::string::npos) << what;
  }
}

TEST(ExperimentReport, BadInputNamesTheFile) {
  const fs::path root = ReportTemp("bad");
  fs::create_directories(root / "empty");
  mnemo::testing::ExpectThrowsNaming(
      [&] { ex::WriteReport(ReportOptionsFor({root / "empty"}, root / "o")); },
      (root / "empty" / "manifest.json").string(), "missing");
  std::vector<ReportCellSpec> cells = ReportThreeTasks();
  cells[2].eval_file = false;
  ReportWriteFolder(root / "noeval", cells);
  mnemo::testing::ExpectThrowsNaming(
      [&] { ex::WriteReport(ReportOptionsFor({root / "noeval"}, root / "o")); },
      (root / "noeval" / "cells" / cells[2].Id() / "eval.csv").string(), "done");
  // A running cell without eval.csv is no error: it is listed outside the statistics.
  cells[2].status = "running";
  ReportWriteFolder(root / "running", cells);
  const ex::ReportSummary s = ex::WriteReport(ReportOptionsFor({root / "running"}, root / "o"));
  EXPECT_EQ(s.done, static_cast<int>(cells.size()) - 1);
  EXPECT_NE(ReportSlurp(root / "o" / "REPORT.md").find("| " + cells[2].Id() + " | running | 0 |"),
            std::string::npos);
  ReportSpit(root / "badjson" / "manifest.json", "{\"suite\": \"x\", \"cells\": [{\"id\": 3}]}");
  mnemo::testing::ExpectThrowsNaming(
      [&] { ex::WriteReport(ReportOptionsFor({root / "badjson"}, root / "o")); },
      (root / "badjson" / "manifest.json").string() + ".cells[0].id", "string");
  ex::ReportOptions none;
  mnemo::testing::ExpectThrowsNaming([&] { ex::WriteReport(none); }, "DIR");
  ex::ReportOptions k = ReportOptionsFor({root / "running"}, root / "o");
  k.final_evaluations = 0;
  mnemo::testing::ExpectThrowsNaming([&] { ex::WriteReport(k); }, "final_evaluations", "got 0");
}

}  // namespace
