// The `mnemo` command. Each subcommand registers itself from its own directory (cli/<name>/):
// add `#include "cli/<name>/command.h"` and one Add<Name>Command(app) line below.
//
// Exit status (cli/common/args.h): 0 success, 1 the work or the writing of its result failed,
// 2 bad arguments (CLI11's own usage errors included). Nothing ends in an uncaught exception.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "cli/audit/command.h"
#include "cli/common/args.h"
#include "cli/common/output_file.h"
#include "cli/env/command.h"
#include "cli/experiment/command.h"
#include "cli/oracle/command.h"
#include "cli/oracle/oracle.h"
#include "cli/train/command.h"
#include "core/errors.h"

namespace {

int Run(CLI::App& app, int argc, char** argv) {
  if (const std::string problem = mnemo::cli::CheckSubcommands(app, argc, argv); !problem.empty()) {
    std::cerr << problem << "\nRun with --help for more information.\n";
    return mnemo::cli::kExitUsage;
  }
  try {
    app.parse(argc, argv);
    return 0;
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // the command printed its reason
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2 (CLI11's own codes are 100-127).
    const int code = app.exit(e);
    return code == 0 ? 0 : mnemo::cli::kExitUsage;
  } catch (const mnemo::InvalidArgument& e) {
    std::cerr << "mnemo: " << e.what() << "\n";
    return mnemo::cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "mnemo: internal error: " << e.what() << "\n";
    return mnemo::cli::kExitFailure;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // The oracle reads and writes through iostreams only; unsyncing makes line I/O fast.
  std::ios::sync_with_stdio(false);
  // Every write to stdout is checked; a lost one makes the exit status non-zero.
  mnemo::cli::UseCheckedStandardOutput();

  CLI::App app{"mnemo: reference testbed for the Mnemo operators (Mnemo-G, Mnemo-pi)", "mnemo"};
  app.set_version_flag("--version",
                       fmt::format("mnemo {} (oracle protocol {})", mnemo::oracle::MnemoVersion(),
                                   mnemo::oracle::kProtocolVersion));
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success; 1 the work, or writing its result, failed; 2 bad arguments.\n"
      "Results written to a regular file (--json, --markdown, --output, --csv) replace it\n"
      "atomically when the work is done; '-' is standard output; devices and FIFOs are written\n"
      "directly.");

  mnemo::audit::AddAuditCommand(app);               // mnemo audit
  mnemo::envcli::AddEnvCommand(app);                // mnemo env
  mnemo::oracle::AddOracleCommand(app);             // mnemo oracle
  mnemo::traincli::AddTrainCommand(app);            // mnemo train
  mnemo::traincli::AddEvalCommand(app);             // mnemo eval
  mnemo::experimentcli::AddExperimentCommand(app);  // mnemo experiment

  int code = Run(app, argc, argv);
  // Output lost on a full disk or a closed descriptor is an error, not a success.
  if (const std::string problem = mnemo::cli::FlushStandardOutput(); !problem.empty()) {
    // Said once: a command that already failed on stdout has printed its own message.
    if (code == 0) {
      std::cerr << problem << "\n";
      code = mnemo::cli::kExitFailure;
    }
  }
  return code;
}
