// The `mnemo oracle` subcommand: registers its options and its callback on the top-level app.
// Each subcommand of `mnemo` lives in its own directory with one Add*Command (cli/main.cc).
#pragma once

#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::oracle {

// `mnemo oracle [--input FILE] [--output FILE]`. Both paths are checked before the first request:
// an input that is missing, unreadable or a directory, an unusable output
// (cli/common/output_file.h) and an output that is the input file are refused with the reason on
// stderr (exit code 2). An answer that cannot be written (ENOSPC, EPIPE, ...) stops the stream with
// exit code 1.
void AddOracleCommand(CLI::App& app);

// The op table printed by `mnemo oracle --help`.
std::string OpTable();

}  // namespace mnemo::oracle
