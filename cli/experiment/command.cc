#include "cli/experiment/command.h"

#include <CLI/CLI.hpp>

#include "cli/experiment/report_command.h"
#include "cli/experiment/run_command.h"

namespace mnemo::experimentcli {

void AddExperimentCommand(CLI::App& app) {
  CLI::App* experiment =
      app.add_subcommand("experiment", "run, plan and report suites of training runs");
  experiment->require_subcommand(1);
  AddRunSubcommand(*experiment);
  AddPlanSubcommand(*experiment);
  AddReportSubcommand(*experiment);
}

}  // namespace mnemo::experimentcli
