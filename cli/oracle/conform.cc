#include "cli/oracle/conform.h"

#include <CLI/CLI.hpp>

namespace mnemo::oracle {

void AddConformCommand(CLI::App& /*oracle*/) {}

}  // namespace mnemo::oracle
