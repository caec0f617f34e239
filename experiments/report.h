// `mnemo experiment report`: merges result folders written by `mnemo experiment run` (or copied
// back from a cluster) and writes REPORT.md, figures/*.svg and the CSVs every number of the report
// comes from.
//
// Input contract (one folder, written by the runner, experiments/runner.*):
//   manifest.json        {"suite", "cells":
//   [{"id","algo","env","mnemo","seed","steps","pair","dir"}],
//                         "paper": [{"algo","env","mnemo","mean","std","budget"}] (optional)}
//   <dir>/cell.json      {"status": "done"|"running"|"failed", "wall_seconds", "attempts",
//   "exit_code"} <dir>/eval.csv       step,mean_return,... (agents/train's evaluation log)
//   <dir>/progress.csv   the training log; its mnemo_* columns are the diagnostics
// A cell whose folder has no cell.json was not run in that folder. The same cell id in two folders
// is an error unless its manifest entry and its files (cell.json, eval.csv, progress.csv) are
// identical, or only one of the folders ran it.
//
// Definitions (all stated in the report too):
//   final score of a cell = the mean of the mean_return of its last K evaluations (K =
//     final_evaluations, fewer when the run has fewer);
//   per task (a pair = an algorithm on an environment, baseline and +Mnemo twin): mean ± std over
//     seeds, IQM, P(+Mnemo > baseline) with its bootstrap interval, Welch's t-test;
//   verdict "helps" when the interval of P(+Mnemo > baseline) lies above ½ AND Welch's p < 0.05
//     (and the mean is higher); "hurts" symmetrically; otherwise "no evidence at this budget";
//   aggregates per algorithm on min–max normalised scores (per task, over every done run of both
//     arms: 0 = the worst run, 1 = the best), IQM with stratified-bootstrap intervals (stats.h);
//   wall-clock overhead per task = mean wall seconds of the +Mnemo cells / baseline − 1.
// Deterministic: each bootstrap draws from its own Rng(seed); the same folders and options give
// the same bytes, whatever the order of the folders. Output: REPORT.md, summary.csv, stats.csv,
// aggregate.csv, profile.csv, curves.csv, diagnostics.csv and figures/*.svg (the *.svg files of an
// older report in figures/ are removed first).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "experiments/stats.h"

namespace mnemo::experiments {

struct ReportOptions {
  std::vector<std::filesystem::path> inputs;  // result folders (>= 1)
  std::filesystem::path out;                  // where REPORT.md goes; "" = the first input
  int final_evaluations = 3;                  // K: the final score averages the last K evaluations
  BootstrapOptions bootstrap;                 // 2000 resamples, 95%
  std::uint64_t seed = 2021;                  // seeds every bootstrap (any fixed value)
  void Validate() const;
};

struct ReportSummary {
  int cells = 0;                 // listed in the manifests (merged)
  int done = 0;                  // included in the statistics
  int pairs = 0;                 // tasks with at least one done cell
  std::filesystem::path report;  // the REPORT.md written
  std::vector<std::filesystem::path> figures;
};

// Reads, merges and writes. Bad input (a missing manifest, a done cell without eval.csv, a
// conflicting duplicate cell) throws InvalidArgument naming the file and the value.
ReportSummary WriteReport(const ReportOptions& options);

}  // namespace mnemo::experiments
