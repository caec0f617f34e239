#include "cli/oracle/oracle.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <exception>
#include <istream>
#include <optional>
#include <ostream>
#include <vector>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "core/errors.h"

namespace mnemo::oracle {
namespace {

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

// What the parser would build from the line, counted outside strings before parsing: nlohmann
// builds and copies values recursively (a line of 10^5 '[' would overflow the stack), allocates
// once per array or object, and finds an object's members by a linear search (10^6 members would
// take hours). An empty string when the line is within every bound, else the reason.
std::string CheckShape(std::string_view line) {
  std::size_t containers = 0;
  int depth = 0;
  // Per open level (up to kMaxLineNesting): is it an object, and its commas so far.
  std::array<bool, kMaxLineNesting + 1> is_object{};
  std::array<std::size_t, kMaxLineNesting + 1> commas{};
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
      if (++depth > kMaxLineNesting)
        return fmt::format("malformed JSON: nested deeper than {} levels", kMaxLineNesting);
      if (++containers > kMaxLineContainers)
        return fmt::format("request: has more than {} arrays and objects, the limit per line",
                           kMaxLineContainers);
      if (depth > 0) {  // (a stray ']' before may have taken the count below 0)
        is_object[depth] = c == '{';
        commas[depth] = 0;
      }
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == ',' && depth > 0 && is_object[depth]) {
      if (++commas[depth] >= kMaxObjectMembers)
        return fmt::format("request: an object has more than {} members, the limit",
                           kMaxObjectMembers);
    }
  }
  return {};
}

bool IsBlank(std::string_view line) {
  return line.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos;
}

}  // namespace

std::string HandleLine(std::string_view line, Backend backend) {
  Json id = nullptr;  // answered when the line has no usable id
  try {
    // The fast reader takes the lines within the shape limits that it can read; the others are
    // checked, and parsed by nlohmann.
    Json request;
    if (!ParseJsonFast(line, request)) {
      if (std::string problem = CheckShape(line); !problem.empty())
        return ErrorResponse(id, problem);
      try {
        request = Json::parse(line.data(), line.data() + line.size());
      } catch (const Json::exception& e) {
        // Syntax errors, and number literals out of the double range (1e999): JSON has no
        // infinities, so neither does a request.
        return ErrorResponse(id, fmt::format("malformed JSON: {}", ParseErrorMessage(e)));
      }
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

    // {"id": id, "ok": true, ...results}; throws NonFiniteOutput rather than print a NaN.
    return SerializeResponse(id, op->handler(request));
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

void StreamOptions::Validate() const {
  if (max_line_bytes == 0) ThrowInvalid("max_line_bytes", "must be > 0 (got 0)");
}

namespace {

// The line being read: at most max_line_bytes + 1 bytes are held (a '\r' may end a line of the
// full length); past that the line is only counted until its newline.
class LineReader {
 public:
  explicit LineReader(std::size_t max_line_bytes) : max_(max_line_bytes) {}

  void Append(const char* data, std::size_t size) {
    total_ += size;
    if (overlong_) return;
    if (text_.size() + size > max_ + 1) {
      overlong_ = true;
      std::string().swap(text_);  // give the memory back
      return;
    }
    // Grow by doubling, but never beyond the most that can be held.
    if (text_.size() + size > text_.capacity())
      text_.reserve(std::min(max_ + 1, std::max(2 * text_.capacity(), text_.size() + size)));
    text_.append(data, size);
  }

  // The answer to the finished line (nullopt for a blank one), and a fresh start.
  std::optional<std::string> Finish(Backend backend) {
    std::optional<std::string> answer;
    if (!overlong_ && !text_.empty() && text_.back() == '\r') text_.pop_back();
    if (overlong_ || text_.size() > max_) {
      const std::size_t bytes = overlong_ ? total_ : text_.size();
      answer = ErrorResponse(nullptr, fmt::format("request: the line has {} bytes, more than the "
                                                  "limit {} (not read)",
                                                  bytes, max_));
    } else if (!IsBlank(text_)) {
      answer = HandleLine(text_, backend);
    }
    text_.clear();
    total_ = 0;
    overlong_ = false;
    return answer;
  }

  bool Empty() const { return total_ == 0; }

 private:
  std::size_t max_;
  std::string text_;
  std::size_t total_ = 0;  // bytes of the line so far, held or not
  bool overlong_ = false;
};

}  // namespace

bool RunOracle(std::istream& in, std::ostream& out, Backend backend, const StreamOptions& options) {
  options.Validate();
  // Flushed per line so that a client can write a request and wait for its answer.
  const auto answer = [&](LineReader& reader) {
    if (const std::optional<std::string> response = reader.Finish(backend)) {
      out << *response << '\n' << std::flush;
      if (!out) return false;  // an answer was lost (full disk, closed pipe): stop here
    }
    return true;
  };
  LineReader reader(options.max_line_bytes);
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr) return true;
  constexpr std::streamsize kChunk = 1 << 16;
  std::vector<char> chunk(static_cast<std::size_t>(kChunk));
  try {
    for (;;) {
      // What the stream holds already, without blocking; else wait for one byte (the stream's
      // buffer then holds what the read brought).
      std::streamsize size = 0;
      if (const std::streamsize available = buffer->in_avail(); available > 0) {
        size = buffer->sgetn(chunk.data(), std::min(available, kChunk));
      } else {
        const int c = buffer->sbumpc();
        if (c == std::char_traits<char>::eof()) break;
        chunk[0] = static_cast<char>(c);
        size = 1;
      }
      const char* data = chunk.data();
      const char* end = data + size;
      while (data != end) {
        const char* newline =
            static_cast<const char*>(std::memchr(data, '\n', static_cast<std::size_t>(end - data)));
        if (newline == nullptr) {
          reader.Append(data, static_cast<std::size_t>(end - data));
          break;
        }
        reader.Append(data, static_cast<std::size_t>(newline - data));
        if (!answer(reader)) return false;
        data = newline + 1;
      }
    }
  } catch (const std::exception&) {
    // A read error (libstdc++'s filebuf throws from underflow): the caller sees bad().
    in.setstate(std::ios::badbit);
    return true;
  }
  in.setstate(std::ios::eofbit);
  // The last line needs no newline.
  if (!reader.Empty() && !answer(reader)) return false;
  return true;
}

}  // namespace mnemo::oracle
