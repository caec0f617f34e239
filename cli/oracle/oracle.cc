#include "cli/oracle/oracle.h"

#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <istream>
#include <ostream>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "core/errors.h"

#ifndef MNEMO_VERSION
#define MNEMO_VERSION "unknown"
#endif

namespace mnemo::oracle {
namespace {

// Requests need two levels (a matrix in an object) plus whatever an id carries; 64 is plenty.
constexpr int kMaxNesting = 64;

// {"id": id, "ok": false, "error": message}. `id` is known to serialize (checked on entry); the
// hand-built fallback keeps even an allocation failure from escaping.
std::string ErrorResponse(const Json& id, std::string_view message) noexcept {
  try {
    Json response = Json::object();
    response["id"] = id;
    response["ok"] = false;
    response["error"] = std::string(message);
    return Serialize(response);
  } catch (...) {
    try {
      return fmt::format("{{\"id\":null,\"ok\":false,\"error\":{}}}", QuoteString(message));
    } catch (...) {
      return R"({"id":null,"ok":false,"error":"internal error"})";
    }
  }
}

// nlohmann prefixes its messages with "[json.exception.parse_error.101] "; the rest is the part a
// reader needs (line, column, what was expected).
std::string ParseErrorMessage(const std::exception& e) {
  const std::string_view what = e.what();
  const std::size_t end = what.find("] ");
  return std::string(end == std::string_view::npos ? what : what.substr(end + 2));
}

// The deepest nesting of arrays and objects on the line, counted outside strings. Checked before
// parsing: nlohmann builds and copies values recursively, so a line of 10^5 '[' would otherwise
// overflow the stack.
int NestingDepth(std::string_view line) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // skip the escaped character
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

bool IsBlank(std::string_view line) {
  return line.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos;
}

}  // namespace

std::string_view MnemoVersion() {
  return MNEMO_VERSION;
}

std::string HandleLine(std::string_view line, Backend backend) {
  Json id = nullptr;  // answered when the line has no usable id
  try {
    if (NestingDepth(line) > kMaxNesting)
      return ErrorResponse(
          id, fmt::format("malformed JSON: nested deeper than {} levels", kMaxNesting));
    Json request;
    try {
      request = Json::parse(line.data(), line.data() + line.size());
    } catch (const Json::exception& e) {
      // Syntax errors, and number literals out of the double range (1e999): JSON has no
      // infinities, so neither does a request.
      return ErrorResponse(id, fmt::format("malformed JSON: {}", ParseErrorMessage(e)));
    }
    if (!request.is_object())
      return ErrorResponse(
          id, fmt::format("request: must be a JSON object (got {})", Describe(request)));

    if (const auto it = request.find("id"); it != request.end()) {
      // The id is echoed verbatim; one that cannot be written back (too deep, or a number out of
      // range such as 1e999) is answered with id null and says why.
      try {
        Serialize(*it);
      } catch (const std::exception& e) {
        return ErrorResponse(id, fmt::format("id: cannot be echoed ({})", e.what()));
      }
      id = *it;
    }

    const std::string name = ReadString(request, "op");
    const Op* op = FindOp(name, backend);
    if (op == nullptr)
      ThrowInvalid(
          "op", fmt::format("unknown op {}; valid ops: {}", QuoteString(name), OpNames(backend)));

    Json response = Json::object();
    response["id"] = id;
    response["ok"] = true;
    Json results = op->handler(request);
    for (auto& [key, value] : results.items()) response[key] = std::move(value);
    return Serialize(response);  // throws NonFiniteOutput rather than print a NaN
  } catch (const InvalidArgument& e) {
    return ErrorResponse(id, e.what());
  } catch (const NonFiniteOutput& e) {
    return ErrorResponse(id, e.what());
  } catch (const std::exception& e) {
    // Eigen, Boost.Math, the standard library: still this line's failure, not the stream's.
    return ErrorResponse(id, fmt::format("internal error: {}", e.what()));
  } catch (...) {
    return ErrorResponse(id, "internal error: unknown exception");
  }
}

bool RunOracle(std::istream& in, std::ostream& out, Backend backend) {
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (IsBlank(line)) continue;
    // Flushed per line so that a client can write a request and wait for its answer.
    out << HandleLine(line, backend) << '\n' << std::flush;
    if (!out) return false;  // an answer was lost (full disk, closed pipe): stop here
  }
  return true;
}

}  // namespace mnemo::oracle
