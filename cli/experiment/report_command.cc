#include "cli/experiment/report_command.h"

#include <CLI/CLI.hpp>

namespace mnemo::experimentcli {

void AddReportSubcommand(CLI::App& experiment) {
  (void)experiment;  // placeholder: `report` lands here
}

}  // namespace mnemo::experimentcli
