// The `mnemo experiment` subcommand: run, plan, report (experiments/ does the work).
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::experimentcli {

void AddExperimentCommand(CLI::App& app);

}  // namespace mnemo::experimentcli
