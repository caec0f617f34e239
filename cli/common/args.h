// Shared argument handling of the `mnemo` commands.
//
// Exit status of every command: 0 success; 1 the work could not be done or its result could not be
// written (a check that could not run, a failed rollout, a write error such as ENOSPC); 2 bad
// arguments, including an output or input path that cannot be used (checked before the work).
#pragma once

#include <cstdint>
#include <string>

namespace CLI {
class App;
class Option;
class Validator;
}  // namespace CLI

namespace mnemo::cli {

inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// Prints `message` to stderr and throws CLI::RuntimeError(exit_code); main() returns that code.
// (CLI11 prints nothing for a RuntimeError, so the reason is printed here.)
[[noreturn]] void Fail(const std::string& message, int exit_code);

// A decimal integer in [0, 2^64 - 1]: digits only (no sign, no spaces, no base prefix). Throws
// mnemo::InvalidArgument "<option>: must be an integer in [0, 18446744073709551615] (got '-1')".
std::uint64_t ParseSeed(const std::string& option, const std::string& text);

// Adds `--seed` (parsed by ParseSeed, so "-1" and values past 2^64 - 1 are refused instead of
// wrapping or clamping) writing *seed; its current value is shown as the default.
CLI::Option* AddSeedOption(CLI::App& app, std::uint64_t* seed, const std::string& description);

// Refuses an empty FILE argument ("--json: empty path; use '-' for standard output"), which would
// otherwise read as "not given" and silently write nothing. Attach with option->check(...).
CLI::Validator NonEmptyPath();

// The first argument that is a subcommand of `app`'s tree is checked before CLI11 parses, so that a
// misspelt subcommand is named with the valid ones ("mnemo: unknown subcommand 'orcale'; valid
// subcommands: audit, env, oracle (did you mean 'oracle'?)") rather than "A subcommand is
// required". Returns the message, or an empty string when the words are fine.
std::string CheckSubcommands(const CLI::App& app, int argc, const char* const* argv);

}  // namespace mnemo::cli
