// `mnemo oracle golden`: golden vectors of the oracle's contract (docs/oracle-golden.md).
//
//   mnemo oracle golden --out DIR [--ops LIST] [--force]
//
// writes DIR/<op>.jsonl for every op of Ops() but `ops` (whose answer is the versions, which
// DIR/manifest.json records), one line per case:
//   {"case": NAME, "kind": "typical"|"edge"|"error", "request": {...}, "response": {...}}
// the response being exactly HandleLine's answer to the request, and DIR/manifest.json: the
// protocol and mnemo versions and, per op, its file, its number of cases per kind and the
// comparison tolerance of every response field with a one-line reason.
//
// The cases are fixed by the code (a fixed seed, no time, no paths): the same build writes the same
// bytes. Every case is checked while it is generated: typical and edge cases must answer ok:true,
// error cases ok:false with an error naming the expected field ("<field>: ...").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cli/oracle/json_io.h"

namespace CLI {
class App;
}  // namespace CLI

namespace mnemo::oracle {

// Registers `mnemo oracle golden` on the `oracle` subcommand.
void AddGoldenCommand(CLI::App& oracle);

// One golden case. `request_text` is the request line as stored (nlohmann's shortest round-trip
// numbers); `response_text` is HandleLine's answer, byte for byte.
struct GoldenCase {
  std::string op;
  std::string name;  // unique within the op
  std::string kind;  // "typical", "edge" or "error"
  std::string request_text;
  std::string response_text;
};

// How one response field is compared.
struct FieldTolerance {
  std::string field;
  // "exact": JSON equality (integers, booleans, strings, the id);
  // "numeric": numbers and nested arrays of numbers, |got − want| ≤ atol + rtol·|want| entrywise,
  //            shapes equal;
  // "error_field": the error message's field, the text before the first ':', must be equal (the
  //            rest of the message is for people and may differ between implementations).
  std::string compare;
  double rtol = 0.0;
  double atol = 0.0;
  std::string reason;
};

// The op names the golden set covers: every op of Ops() except `ops`, in Ops() order.
std::vector<std::string> GoldenOps();

// The cases of `ops` (each a name of GoldenOps(); empty = all), in GoldenOps() order. Throws
// mnemo::InvalidArgument naming "--ops" for an unknown name or `ops`, std::logic_error when a case
// does not answer as its kind says (a bug in the case list or a change of the oracle).
std::vector<GoldenCase> GoldenCases(const std::vector<std::string>& ops = {});

// The tolerance of every response field of `op` ("id", "ok" and "error" included).
std::vector<FieldTolerance> GoldenTolerances(std::string_view op);
// The same read back from a manifest's entry for one op ({"file": ..., "tolerances": {...}}).
std::vector<FieldTolerance> TolerancesFromManifest(const Json& op_entry);

// One line of DIR/<op>.jsonl for `c` (no newline).
std::string GoldenLine(const GoldenCase& c);
// DIR/manifest.json's content for `cases`.
Json GoldenManifest(const std::vector<GoldenCase>& cases);

// The differences between a stored response and an answer, by `tolerances`: empty when they agree.
// Every field of `want` must be in `got` and have a tolerance; fields only in `got` are ignored
// (a later minor version may add response fields). Each difference names the field and the entry:
// "plan[1][0]: got 0.25, want 0.2500001 (|diff| 1e-07 > atol 1e-08 + rtol 0 · |want|)".
std::vector<std::string> CompareResponses(const Json& want,
                                          const Json& got,
                                          const std::vector<FieldTolerance>& tolerances);

// Writes the set for `ops` into `dir`: the files go to a temporary directory beside `dir`, which is
// renamed to `dir` at the end. `dir` must not exist, or be empty, or (with `force`) hold only a
// previous golden set (manifest.json and *.jsonl files), which is replaced. Throws
// mnemo::InvalidArgument naming "--out" (an existing non-empty dir without force, a file, a
// missing parent) and std::runtime_error for a failed write.
void WriteGoldenSet(const std::string& dir, const std::vector<std::string>& ops, bool force);

}  // namespace mnemo::oracle
