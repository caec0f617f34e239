#include "cli/experiment/report_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "experiments/report.h"

namespace mnemo::experimentcli {

namespace {

struct ReportArgs {
  std::vector<std::string> dirs;
  std::string out;
  int final_evaluations = experiments::ReportOptions{}.final_evaluations;
  int resamples = experiments::BootstrapOptions{}.resamples;
  std::uint64_t seed = experiments::ReportOptions{}.seed;
  bool quiet = false;
};

void RunReport(const ReportArgs& args) {
  experiments::ReportOptions options;
  for (const std::string& d : args.dirs) options.inputs.emplace_back(d);
  options.out = args.out;
  options.final_evaluations = args.final_evaluations;
  options.bootstrap.resamples = args.resamples;
  options.seed = args.seed;
  const experiments::ReportSummary s = experiments::WriteReport(options);
  if (!args.quiet)
    std::cout << fmt::format("wrote {} ({} cells, {} done, {} tasks, {} figures)\n",
                             s.report.string(), s.cells, s.done, s.pairs, s.figures.size());
}

}  // namespace

void AddReportSubcommand(CLI::App& experiment) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* report = experiment.add_subcommand(
      "report",
      "merge result folders and write REPORT.md, figures/*.svg and the CSVs behind every number");
  report->add_option("DIR", args->dirs, "result folders written by `mnemo experiment run` (merged)")
      ->required()
      ->expected(1, -1);
  report->add_option("--out", args->out, "where REPORT.md goes (default: the first DIR)");
  report
      ->add_option("--final-evals", args->final_evaluations,
                   "final score = mean of the last K evaluations")
      ->capture_default_str();
  report->add_option("--resamples", args->resamples, "bootstrap resamples")->capture_default_str();
  report->add_option("--seed", args->seed, "seed of the bootstrap")->capture_default_str();
  report->add_flag("--quiet", args->quiet, "print nothing on success");
  report->callback([args] { RunReport(*args); });
}

}  // namespace mnemo::experimentcli
