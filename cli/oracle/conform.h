// `mnemo oracle conform` (placeholder: registered, not yet implemented).
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::oracle {

// Registers `mnemo oracle conform` on the `oracle` subcommand.
void AddConformCommand(CLI::App& oracle);

}  // namespace mnemo::oracle
