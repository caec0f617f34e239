// `mnemo experiment report DIR...`: registered on the `experiment` subcommand by command.cc.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::experimentcli {

void AddReportSubcommand(CLI::App& experiment);

}  // namespace mnemo::experimentcli
