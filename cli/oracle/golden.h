// `mnemo oracle golden` (placeholder: registered, not yet implemented).
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::oracle {

// Registers `mnemo oracle golden` on the `oracle` subcommand.
void AddGoldenCommand(CLI::App& oracle);

}  // namespace mnemo::oracle
