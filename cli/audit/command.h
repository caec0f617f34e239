// The `mnemo audit` subcommand: runs the claim checkers of theory/ and prints the ledger.
#pragma once

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::audit {

// `mnemo audit [--claim ID]... [--depth default|deep] [--seed N] [--json FILE] [--markdown FILE]
//              [--list]`.
// Every argument, and every output path, is checked before the first claim runs. --claim takes a
// ledger id in any of its spellings (B5 = B.5 = b5, cli/audit/claims.h); --list prints each id with
// what it refers to (only the --claim ids when some are given). --json/--markdown FILE are written
// atomically (cli/common/output_file.h); with '-' (stdout) the table goes to stderr instead.
// Exit status 0 when every requested check ran (a refuted claim is a result, not a failure);
// 1 when a check could not run or a result could not be written; 2 on bad arguments (unknown claim
// id, unknown depth, bad seed, unusable output path).
void AddAuditCommand(CLI::App& app);

}  // namespace mnemo::audit
