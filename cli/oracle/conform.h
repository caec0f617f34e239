// `mnemo oracle conform`: the conformance harness (docs/oracle-conformance.md).
//
// Starts a candidate implementation of the oracle's JSON Lines protocol (docs/oracle.md) as a
// child process, asks it which ops it serves, sends it property-based requests per op (the op's
// edge cases, then random valid and invalid ones, seeded), answers each request in-process with
// the reference (HandleLine) and compares every response field within |x − y| <= atol + rtol |y|.
// A mismatch is shrunk to a minimal failing request. Crashes, timeouts, malformed or out-of-order
// answers and output floods are reported as such; the harness never hangs (conform_child.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::oracle {

// Exit statuses of `mnemo oracle conform` (2 is the CLI's usage error).
inline constexpr int kConformPass = 0;
inline constexpr int kConformMismatch = 1;  ///< some answer differs from the reference
inline constexpr int kConformUsage = 2;     ///< bad options; an --ops op the candidate lacks
inline constexpr int kConformProtocol = 3;  ///< malformed / wrong-id / out-of-order answer, flood
inline constexpr int kConformCrash = 4;     ///< the candidate exited or died mid-stream
inline constexpr int kConformTimeout = 5;   ///< no answer within --timeout

struct ConformOptions {
  /// The candidate, run as `/bin/sh -c candidate`. Required.
  std::string candidate;
  /// Ops to check (empty: every op the candidate claims that the harness knows).
  std::vector<std::string> ops;
  /// Random cases per op, after the op's fixed edge cases. Default 100: a few seconds per op
  /// for a Python candidate.
  int cases = 100;
  /// Seeds the per-op case streams; the same seed sends the same requests.
  std::uint64_t seed = 1;
  /// Tolerances |x − y| <= atol + rtol |y| (y: the reference). Defaults: a double candidate
  /// (1e-9 relative: a few hundred ulps of reordered double arithmetic; 1e-12 absolute for
  /// results that are 0 up to cancellation). A float32 candidate needs ~1e-5 / 1e-6.
  double rtol = 1e-9;
  double atol = 1e-12;
  /// Seconds allowed for each answer (from the request's first byte to the answer's newline).
  double timeout_seconds = 10.0;
  /// Seconds allowed for the first answer (the `ops` handshake), which includes the candidate's
  /// start-up (an interpreter, imports). Default 30.
  double startup_timeout_seconds = 30.0;
  /// Caps on one answer line and on the candidate's whole output (flooding).
  std::size_t max_line_bytes = std::size_t{1} << 20;
  std::size_t max_total_bytes = std::size_t{1} << 28;
  /// Requests the shrinker may send per mismatch.
  int shrink_budget = 400;

  // InvalidArgument naming the option ("--rtol: must be >= 0 (got -1)").
  void Validate() const;
};

// Runs the harness, writing the report to `report`; returns one of the kConform* statuses.
// Throws InvalidArgument for bad options (before starting the candidate).
int RunConform(const ConformOptions& options, std::ostream& report);

// Registers `mnemo oracle conform` on the `oracle` subcommand.
void AddConformCommand(CLI::App& oracle);

}  // namespace mnemo::oracle
