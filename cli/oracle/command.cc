#include "cli/oracle/command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli/common/args.h"
#include "cli/common/output_file.h"
#include "cli/oracle/conform.h"
#include "cli/oracle/golden.h"
#include "cli/oracle/ops.h"
#include "cli/oracle/oracle.h"

namespace mnemo::oracle {
namespace {

struct OracleArgs {
  std::string input = "-";            // "-" is stdin
  std::string output = "-";           // "-" is stdout
  std::string backend = "reference";  // or "fast"
};

[[noreturn]] void Fail(const std::string& problem, int exit_code) {
  cli::Fail(fmt::format("mnemo oracle: {}", problem), exit_code);
}

void Run(const OracleArgs& args) {
  // Both paths are checked before the first request is read.
  std::optional<cli::OutputTarget> target;
  try {
    cli::CheckInputPath("--input", args.input);
    target = cli::ResolveOutput("--output", args.output);
  } catch (const cli::FileError& e) {
    Fail(e.what(), cli::kExitUsage);
  }
  // Writing the answers over the requests would destroy them (a symlink or hard link included;
  // and `--output f < f`).
  const std::optional<cli::FileId> input_id =
      args.input == "-" ? cli::IdentifyFile("/dev/stdin") : cli::IdentifyFile(args.input);
  if (input_id && target->id && *input_id == *target->id &&
      target->mode != cli::OutputMode::kDirect)
    Fail(fmt::format("--input '{}' and --output '{}' are the same file; the answers would replace "
                     "the requests: give another --output",
                     args.input == "-" ? "-" : args.input, args.output),
         cli::kExitUsage);

  std::ifstream input_file;
  if (args.input != "-") {
    input_file.open(args.input);
    if (!input_file.is_open())
      Fail(fmt::format("--input '{}': cannot open: {}", args.input, std::strerror(errno)),
           cli::kExitUsage);
  }
  std::optional<cli::OutputFile> output;
  try {
    output.emplace(*target);
  } catch (const cli::FileError& e) {
    Fail(e.what(), cli::kExitUsage);
  }
  std::istream& in = args.input == "-" ? std::cin : input_file;
  // Requests that fail are answered ok:false; the exit code stays 0. A lost answer is an error.
  const Backend backend = args.backend == "fast" ? Backend::kFast : Backend::kReference;
  const bool written = RunOracle(in, output->stream(), backend);
  try {
    output->Commit();
  } catch (const cli::FileError& e) {
    Fail(e.what(), cli::kExitFailure);
  }
  if (!written) Fail(fmt::format("--output '{}': cannot write", args.output), cli::kExitFailure);
  // (Commit above reports the reason of a lost answer; this is only a safety net.)
  if (in.bad()) Fail(fmt::format("--input '{}': read error", args.input), cli::kExitFailure);
}

}  // namespace

std::string OpTable() {
  std::string table =
      "Requests, one JSON object per line: {\"id\": any, \"op\": NAME, ...fields}\n"
      "Responses, one per line, in order: {\"id\": same, \"ok\": true, ...} or\n"
      "                                    {\"id\": same, \"ok\": false, \"error\": \"...\"}\n\n";
  table +=
      fmt::format("  {:<21} {}\n  {:<21} -> {}\n", "op", "request fields", "", "response fields");
  for (const Op& op : Ops())
    table += fmt::format("  {:<21} {}\n  {:<21} -> {}\n", op.name, op.fields, "", op.returns);
  table += fmt::format(
      "\nNumbers are printed with 17 significant digits. Protocol version {}.\n"
      "Every field, type, default and error: docs/oracle.md\n",
      kProtocolVersion);
  return table;
}

void AddOracleCommand(CLI::App& app) {
  auto args = std::make_shared<OracleArgs>();
  CLI::App* oracle = app.add_subcommand(
      "oracle", "Answer JSON Lines requests with the reference operators (docs/oracle.md)");
  oracle
      ->add_option("--input", args->input,
                   "Request file, one JSON object per line ('-': stdin); not a directory, not "
                   "the --output file")
      ->capture_default_str()
      ->check(cli::NonEmptyPath());
  oracle
      ->add_option("--output", args->output,
                   "Response file ('-': stdout). A regular file is replaced atomically at the end "
                   "of input (symlinks written through); a device or FIFO is written line by line")
      ->capture_default_str()
      ->check(cli::NonEmptyPath());
  oracle
      ->add_option("--backend", args->backend,
                   "reference: the reference operators (double; the contract's numbers); fast: "
                   "the agents' batched float32 kernels, for the ops they implement (the `ops` "
                   "request lists them)")
      ->check(CLI::IsMember({"reference", "fast"}))
      ->capture_default_str();
  oracle->footer(OpTable());
  AddGoldenCommand(*oracle);
  AddConformCommand(*oracle);
  // `mnemo oracle golden|conform ...` run their own callbacks; the oracle answers requests only
  // when called without one.
  oracle->callback([args, oracle] {
    if (!oracle->get_subcommands().empty()) return;
    Run(*args);
  });
}

}  // namespace mnemo::oracle
