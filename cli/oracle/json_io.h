// JSON in and out for the oracle (docs/oracle.md).
//
// In: typed readers for request fields. Each throws mnemo::InvalidArgument whose message names the
// field and the problem ("query: entry [2] must be a number (got string \"x\")"). A field that is
// absent or null is "not given": required readers throw "<field>: required", the others return
// their fallback. Every number read is checked finite.
//
// Out: our own serializer, because nlohmann's dump() prints the shortest round-trip form and the
// contract is 17 significant digits ("{:.17g}") for every double; integers stay integers. A
// non-finite double is never printed: Serialize throws NonFiniteOutput naming where it was.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace mnemo::oracle {

// Requests and responses keep their key order (so an echoed object id reads as it was sent).
using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// Limits (docs/oracle.md, "Limits"). Generous for real use, they bound the memory and the time one
// request can take; past one, the answer is ok:false naming the field, the size and the limit.

// Bytes of one request line, its newline not counted. RunOracle checks it while reading: a longer
// line is never held whole in memory.
inline constexpr std::size_t kMaxLineBytes = std::size_t{32} << 20;  // 32 MiB
// Nesting of arrays and objects (a request needs two levels, a matrix in an object, plus whatever
// an id carries), checked before parsing: the parser recurses.
inline constexpr int kMaxLineNesting = 64;
// Arrays and objects in one line (a matrix of r rows is r + 1), checked before parsing: each costs
// the parser a heap allocation, whatever its few bytes of text.
inline constexpr std::size_t kMaxLineContainers = 1'000'000;
// Members of one object (the parser's objects keep their order: a lookup is a linear search).
inline constexpr std::size_t kMaxObjectMembers = 10'000;
// Entries of a vector field, and of a matrix field (rows × columns).
inline constexpr std::size_t kMaxVectorEntries = 1'000'000;
inline constexpr std::size_t kMaxMatrixEntries = 4'000'000;
// Sinkhorn (sinkhorn, categorical_fuse, gaussian_sample_fuse): max_iter, the plan's entries n·m,
// and the work n·m·max_iter (one sweep touches every entry of the plan).
inline constexpr long long kMaxSinkhornIterations = 1'000'000;
inline constexpr std::size_t kMaxPlanEntries = 4'000'000;
inline constexpr double kMaxSinkhornWork = 1e10;
// The attention kernel's work m·d·d_s (m keys, W_k of d × d_s).
inline constexpr double kMaxAttentionWork = 1e10;

// Throws InvalidArgument "<field>: has <count> entries, more than the limit <limit>" past `limit`.
void RequireEntriesAtMost(std::size_t count, std::size_t limit, std::string_view field);

// The request on `line`: the same value (types, key order, duplicate keys) and the same
// exceptions as Json::parse, faster on the lines clients write (ASCII strings without escapes). A
// line the fast reader does not take whole goes through Json::parse, unbounded: HandleLine checks
// the shape limits first.
Json ParseJson(std::string_view line);
// The fast reader alone: true and `out` set when it took the whole line (then `out` is what
// Json::parse gives); false when the line needs Json::parse (escapes, non-ASCII bytes, a syntax
// error, an integer beyond 64 bits, ...) or is beyond a shape limit (kMaxLineNesting,
// kMaxLineContainers, kMaxObjectMembers).
bool ParseJsonFast(std::string_view line, Json& out);

// ---------------------------------------------------------------------------------------------
// Readers. `request` is a JSON object.

// True iff `field` is present and not null.
bool Has(const Json& request, std::string_view field);

double ReadDouble(const Json& request, std::string_view field);
double ReadDouble(const Json& request, std::string_view field, double fallback);
std::optional<double> ReadOptionalDouble(const Json& request, std::string_view field);

// A JSON integer (or a number with an integral value, e.g. 3.0) in [lo, hi].
long long ReadInteger(
    const Json& request, std::string_view field, long long fallback, long long lo, long long hi);
// A non-negative integer (counts such as k).
std::size_t ReadCount(const Json& request, std::string_view field, std::size_t fallback);
// An integer that fits an int.
int ReadInt(const Json& request, std::string_view field, int fallback);

std::string ReadString(const Json& request, std::string_view field);
std::string ReadString(const Json& request, std::string_view field, std::string_view fallback);

// An array of numbers. An empty array is an empty vector.
Eigen::VectorXd ReadVector(const Json& request, std::string_view field);
Eigen::VectorXd ReadVector(const Json& request,
                           std::string_view field,
                           const Eigen::VectorXd& fallback);

// An array of rows, each an array of numbers of one length (ragged rows are an error). An empty
// array is a 0 × 0 matrix.
Eigen::MatrixXd ReadMatrix(const Json& request, std::string_view field);

// ---------------------------------------------------------------------------------------------
// Writers.

Json ToJson(const Eigen::VectorXd& v);           // array of numbers
Json ToJson(const Eigen::MatrixXd& m);           // array of rows
Json ToJson(const std::vector<std::size_t>& v);  // array of integers

// Thrown by Serialize on a NaN or an infinity. what() reads
// "<field>: output entry [i][j] is not finite (got nan)"; field() is the top-level key.
class NonFiniteOutput : public std::runtime_error {
 public:
  NonFiniteOutput(std::string field, const std::string& message)
      : std::runtime_error(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// "{:.17g}": 17 significant digits, enough for every double to round-trip exactly. The one
// exception is negative zero, written "-0.0" so that its sign survives the parse.
std::string FormatDouble(double x);

// A JSON string literal, quotes included. Invalid UTF-8 is replaced by U+FFFD so that the output
// is always valid JSON, whatever bytes came in.
std::string QuoteString(std::string_view s);

// One line of compact JSON (no newline). Throws NonFiniteOutput, and std::invalid_argument when
// nested deeper than `max_depth` (bounds the recursion on an adversarial echoed id).
std::string Serialize(const Json& value, int max_depth = 128);

// Serialize of the object {"id": id, "ok": true, ...every member of `results`}, without building
// it (`results` is an object whose keys are neither "id" nor "ok").
std::string SerializeResponse(const Json& id, const Json& results);

// A short, printable rendering of a request value for error messages: `string "abc"`, `number 3`,
// `array`, `object`, ... (long strings are cut).
std::string Describe(const Json& value);

}  // namespace mnemo::oracle
