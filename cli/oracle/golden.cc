#include "cli/oracle/golden.h"

#include <CLI/CLI.hpp>

namespace mnemo::oracle {

void AddGoldenCommand(CLI::App& /*oracle*/) {}

}  // namespace mnemo::oracle
