#include "cli/experiment/run_command.h"

#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/common/args.h"
#include "cli/common/output_file.h"
#include "core/errors.h"
#include "experiments/plan.h"
#include "experiments/runner.h"
#include "experiments/suite.h"

namespace mnemo::experimentcli {
namespace {

namespace fs = std::filesystem;
using cli::Fail;

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void OnStopSignal(int signo) {
  g_stop_signal = signo;
}

// The binary the cells run: --mnemo-binary, else this very program.
fs::path MnemoBinary(const std::string& given) {
  if (!given.empty()) return fs::absolute(given);
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    Fail("mnemo experiment: cannot find this program (/proc/self/exe): use --mnemo-binary",
         cli::kExitFailure);
  return self;
}

struct RunArgs {
  std::string suite, out, only, binary;
  int jobs = 1;
};

int Run(const RunArgs& a) {
  experiments::RunnerOptions options;
  options.out_dir = a.out;
  options.jobs = a.jobs;
  options.only = a.only;
  options.mnemo_binary = MnemoBinary(a.binary);
  options.progress = &std::cerr;
  const char* term = std::getenv("TERM");
  options.tty = isatty(STDERR_FILENO) == 1 && !(term != nullptr && std::string(term) == "dumb");
  options.stop = &g_stop_signal;

  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a signal cuts the runner's sleep short
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &action, nullptr);

  experiments::RunnerSummary summary;
  try {
    std::string text;
    const experiments::Suite suite = experiments::LoadSuiteFile(a.suite, &text);
    summary = experiments::RunSuite(suite, text, a.suite, options);
  } catch (const InvalidArgument& e) {
    Fail(fmt::format("mnemo experiment run: {}", e.what()), cli::kExitUsage);
  } catch (const std::exception& e) {
    Fail(fmt::format("mnemo experiment run: {}", e.what()), cli::kExitFailure);
  }
  if (summary.stopped) return 128 + static_cast<int>(g_stop_signal);
  return summary.failed > 0 ? cli::kExitFailure : 0;
}

struct PlanArgs {
  std::string suite, out, only, binary, emit, output = "-";
  int requeue_margin = 300;
};

void Plan(const PlanArgs& a) {
  try {
    const experiments::Suite suite = experiments::LoadSuiteFile(a.suite);
    const std::vector<experiments::Cell> cells =
        experiments::SelectCells(experiments::SuiteCells(suite), a.only);
    experiments::PlanOptions options;
    options.suite_path = fs::absolute(a.suite).lexically_normal().string();
    options.out_dir = fs::absolute(a.out).lexically_normal().string();
    options.mnemo_binary = MnemoBinary(a.binary).lexically_normal().string();
    options.requeue_margin_seconds = a.requeue_margin;
    const std::string text = a.emit == "slurm" ? experiments::PlanSlurm(suite, cells, options)
                                               : experiments::PlanParallel(cells, options);
    cli::OutputFile file(cli::ResolveOutput("--output", a.output));
    file.stream() << text;
    file.Commit();
  } catch (const InvalidArgument& e) {
    Fail(fmt::format("mnemo experiment plan: {}", e.what()), cli::kExitUsage);
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo experiment plan: {}", e.what()), cli::kExitFailure);
  }
}

}  // namespace

void AddRunSubcommand(CLI::App& experiment) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = experiment.add_subcommand(
      "run", "Run a suite's cells as `mnemo train` processes; skips finished, resumes interrupted");
  cmd->add_option("SUITE", args->suite, "suite file (YAML; experiments/suites/)")->required();
  cmd->add_option("--out", args->out, "output directory (the suite is frozen in it)")->required();
  cmd->add_option("--jobs", args->jobs, "cells at a time (default 1)");
  cmd->add_option("--only", args->only,
                  "run only the cells whose id matches this regular expression");
  cmd->add_option("--mnemo-binary", args->binary,
                  "the mnemo executable the cells run (default: this one)");
  cmd->footer(
      "Cell ids: <algo>[+mnemo]__<env id, '/' -> '_'>__s<seed>. Each cell's files are in\n"
      "OUT/cells/<id>/ (the run directory, train.log, cell.json). SIGINT/SIGTERM stop the\n"
      "cells (they keep their checkpoints); run the same command again to resume.\n"
      "Exit status: 0 every selected cell done; 1 a cell failed (the others ran); 2 bad\n"
      "arguments or suite; 128+N stopped by signal N.");
  cmd->callback([args]() {
    const int code = Run(*args);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

void AddPlanSubcommand(CLI::App& experiment) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = experiment.add_subcommand(
      "plan", "Write a Slurm job-array script or a GNU parallel job list for a suite's cells");
  cmd->add_option("SUITE", args->suite, "suite file (YAML)")->required();
  cmd->add_option("--out", args->out, "the suite's output directory, as the tasks will use it")
      ->required();
  cmd->add_option("--emit", args->emit, "slurm | parallel")
      ->required()
      ->check(CLI::IsMember({"slurm", "parallel"}));
  cmd->add_option("--only", args->only, "plan only the cells whose id matches this expression");
  cmd->add_option("--mnemo-binary", args->binary,
                  "the mnemo executable on the cluster (default: this one)");
  cmd->add_option("--requeue-margin", args->requeue_margin,
                  "slurm: seconds before the time limit at which a task stops and requeues "
                  "(default 300)");
  cmd->add_option("--output", args->output, "file to write (default '-': standard output)")
      ->check(cli::NonEmptyPath());
  cmd->footer(
      "Every task runs `mnemo experiment run SUITE --out DIR --only '^<id>$' --jobs 1`, which\n"
      "skips a finished cell and resumes an interrupted one: resubmitting is always safe.\n"
      "GNU parallel: `parallel -j N < jobs.txt`.");
  cmd->callback([args]() { Plan(*args); });
}

}  // namespace mnemo::experimentcli
