// `mnemo oracle`: a JSON Lines interface to the reference operators, for checking faster
// implementations against them. The contract is docs/oracle.md.
//
// One request per line in, one response per line out, in order, flushed per line:
//   {"id": any, "op": NAME, ...fields}  →  {"id": same, "ok": true, ...results}
//                                       or {"id": same, "ok": false, "error": "message"}
// Nothing on a line can stop the stream: every failure (malformed JSON, unknown op, bad field,
// a non-finite result, any exception) becomes an ok:false answer for that line.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>
#include <string_view>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"

namespace mnemo::oracle {

// The version of the request/response contract (docs/oracle.md, "Versioning"): the major number
// changes when an existing name, default or meaning changes; the minor when something is added.
inline constexpr std::string_view kProtocolVersion = "1.2";

// The project's version (CMake's PROJECT_VERSION; defined in version.cc).
std::string_view MnemoVersion();

// The response to one request line, without the trailing newline, by `backend`'s op table.
// Never throws.
std::string HandleLine(std::string_view line, Backend backend = Backend::kReference);

// How RunOracle reads its input.
struct StreamOptions {
  // Bytes of one line, its line end not counted (> 0). A longer line is answered
  // {"id": null, "ok": false, "error": "request: the line has N bytes, more than the limit M (not
  // read)"}: its bytes are counted and dropped as they come, up to its newline, never held whole.
  std::size_t max_line_bytes = kMaxLineBytes;

  void Validate() const;  // throws InvalidArgument naming the field
};

// Answers every non-blank line of `in` on `out`, flushing after each answer, until end of input.
// A trailing '\r' is dropped from each line (CRLF input). The input is read in chunks of what the
// stream has (a coprocess's line is answered as soon as it arrives). Returns false, at once, when
// an answer could not be written (`out` failed); true at the end of input, and on a read error
// (then `in.bad()`).
bool RunOracle(std::istream& in,
               std::ostream& out,
               Backend backend = Backend::kReference,
               const StreamOptions& options = {});

}  // namespace mnemo::oracle
