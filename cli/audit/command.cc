#include "cli/audit/command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/audit/claims.h"
#include "cli/audit/witnesses.h"
#include "cli/common/args.h"
#include "cli/common/output_file.h"
#include "core/errors.h"
#include "theory/audit.h"

namespace mnemo::audit {
namespace {

using cli::Fail;

struct AuditArgs {
  std::vector<std::string> claims;
  std::string depth = "default";
  std::uint64_t seed = theory::AuditContext{}.seed;
  std::string json_path;
  std::string markdown_path;
  std::string witnesses_dir;  // --emit-witnesses
  bool list = false;
};

// The ledger ids named by --claim, in ledger order, each once.
std::vector<std::string> CanonicalClaims(const std::vector<std::string>& words) {
  const std::vector<std::string>& ledger = theory::LedgerOrder();
  std::vector<std::string> named;
  try {
    for (const std::string& word : words) named.push_back(CanonicalClaimId(word, ledger));
  } catch (const mnemo::InvalidArgument& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
  }
  std::vector<std::string> ids;
  for (const std::string& id : ledger)
    if (std::find(named.begin(), named.end(), id) != named.end()) ids.push_back(id);
  return ids;
}

void List(const std::vector<std::string>& ids) {
  const std::vector<std::string>& shown = ids.empty() ? theory::LedgerOrder() : ids;
  for (const std::string& id : shown) {
    const std::string description = ClaimDescription(id);
    std::cout << fmt::format(
        "{:<17} {}\n", id,
        description.empty() ? "(not described in cli/audit/claims.cc)" : description);
  }
}

std::optional<cli::OutputFile> OpenOutput(const std::optional<cli::OutputTarget>& target) {
  if (!target) return std::nullopt;
  try {
    return std::optional<cli::OutputFile>(std::in_place, *target);
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
  }
}

void Write(std::optional<cli::OutputFile>& file, const std::string& text) {
  if (!file) return;
  try {
    file->stream() << text;
    file->Commit();
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitFailure);
  }
}

void Run(const AuditArgs& args) {
  // Every argument and output path is checked before the first claim runs (a deep audit takes
  // minutes).
  const std::vector<std::string> claims = CanonicalClaims(args.claims);
  theory::AuditContext context;
  try {
    context.depth = theory::ParseDepth(args.depth, "--depth");
  } catch (const mnemo::InvalidArgument& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
  }
  context.seed = args.seed;
  if (args.list) {
    List(claims);
    return;
  }
  std::optional<cli::OutputTarget> json_target, markdown_target;
  try {
    if (!args.json_path.empty()) json_target = cli::ResolveOutput("--json", args.json_path);
    if (!args.markdown_path.empty())
      markdown_target = cli::ResolveOutput("--markdown", args.markdown_path);
    if (json_target && markdown_target) cli::RequireDistinct(*json_target, *markdown_target);
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
  }
  if (!args.witnesses_dir.empty()) {
    try {
      CheckWitnessDir(args.witnesses_dir);
    } catch (const mnemo::InvalidArgument& e) {
      Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
    }
  }
  std::optional<cli::OutputFile> json_file = OpenOutput(json_target);
  std::optional<cli::OutputFile> markdown_file = OpenOutput(markdown_target);
  // With a ledger on stdout, the table goes to stderr so that stdout stays parseable.
  const bool ledger_on_stdout = args.json_path == "-" || args.markdown_path == "-";
  std::ostream& table = ledger_on_stdout ? std::cerr : std::cout;

  theory::AuditRun run;
  try {
    const auto start = std::chrono::steady_clock::now();
    run = theory::RunAudit(context, claims);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    table << theory::LedgerTable(run)
          << fmt::format("{} claims checked at depth '{}' (seed {}) in {:.1f} s\n",
                         run.reports.size(), args.depth, context.seed, seconds);
  } catch (const mnemo::InvalidArgument& e) {
    Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitUsage);
  }
  Write(json_file, theory::LedgerJson(run).dump(2) + "\n");
  Write(markdown_file, theory::LedgerMarkdown(run));
  if (!args.witnesses_dir.empty()) {
    const WitnessSet witnesses = GenerateWitnesses(theory::LedgerJson(run));
    try {
      WriteWitnesses(args.witnesses_dir, witnesses);
    } catch (const std::exception& e) {
      Fail(fmt::format("mnemo audit: {}", e.what()), cli::kExitFailure);
    }
    // The index goes where the table went, so that a ledger on stdout stays parseable.
    table << fmt::format("witnesses in {}:\n", args.witnesses_dir);
    for (const std::string& line : witnesses.index) table << "  " << line << "\n";
  }
  if (!run.failures.empty())
    Fail(fmt::format("mnemo audit: {} check(s) could not run", run.failures.size()),
         cli::kExitFailure);
}

}  // namespace

void AddAuditCommand(CLI::App& app) {
  auto args = std::make_shared<AuditArgs>();
  CLI::App* cmd = app.add_subcommand(
      "audit",
      "Check every theoretical claim of the paper numerically and print the ledger: claim, "
      "verdict (holds, holds-with-correction, refuted, ill-posed), one-line evidence. About 10 s "
      "at the default depth, about 2 min at --depth deep (2 cores).");
  cmd->add_option("--claim", args->claims,
                  "Only these claim ids (repeatable). Case, dots and parentheses are ignored: "
                  "B5 = B.5, b1 = B.1. `mnemo audit --list` prints every id and what it refers to");
  cmd->add_option("--depth", args->depth,
                  "Search depth: default (about 10 s on 2 cores) or deep (about 2 min)")
      ->capture_default_str();
  cli::AddSeedOption(*cmd, &args->seed, "Base seed of every check, an integer in [0, 2^64 - 1]");
  CLI::Option* json =
      cmd->add_option(
             "--json", args->json_path,
             "Write the full ledger as JSON to FILE ('-': stdout; the table then goes to stderr)")
          ->check(cli::NonEmptyPath());
  CLI::Option* markdown =
      cmd->add_option("--markdown", args->markdown_path,
                      "Write the full ledger as Markdown to FILE ('-': stdout, as for --json)")
          ->check(cli::NonEmptyPath());
  CLI::Option* witnesses =
      cmd->add_option("--emit-witnesses", args->witnesses_dir,
                      "Write DIR/<claim>.py for every refuted or corrected claim: a Python script "
                      "(numpy + fractions) that rebuilds the witness from the ledger's numbers and "
                      "exits non-zero if the violation does not reproduce; DIR/index.txt lists "
                      "the claims without one and why (docs/audit-witnesses.md)")
          ->check(cli::NonEmptyPath());
  cmd->add_flag("--list", args->list,
                "List the claim ids (those of --claim, if given) with what each refers to, and "
                "exit")
      ->excludes(json)
      ->excludes(markdown)
      ->excludes(witnesses);
  cmd->footer(
      "FILE outputs: a regular file (or a new one) is replaced atomically once the audit is done "
      "(symlinks are written through); devices and FIFOs are written directly. Every path is "
      "checked before the first claim runs.");
  cmd->callback([args] { Run(*args); });
}

}  // namespace mnemo::audit
