// `mnemo experiment run SUITE --out DIR` and `mnemo experiment plan SUITE --out DIR --emit ...`:
// registered on the `experiment` subcommand by command.cc (experiments/runner.h, plan.h do the
// work).
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::experimentcli {

void AddRunSubcommand(CLI::App& experiment);
void AddPlanSubcommand(CLI::App& experiment);

}  // namespace mnemo::experimentcli
