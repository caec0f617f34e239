#include "cli/oracle/json_io.h"

#include <fmt/compile.h>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>

#include "core/errors.h"

namespace mnemo::oracle {
namespace {

// The largest integer a double holds exactly: counts beyond it cannot be meant.
constexpr long long kMaxExactInteger = 9007199254740992LL;  // 2^53

// The value of `field`, or nullptr when it is absent or null ("not given").
const Json* Find(const Json& request, std::string_view field) {
  const auto it = request.find(std::string(field));
  if (it == request.end() || it->is_null()) return nullptr;
  return &*it;
}

const Json& Require(const Json& request, std::string_view field) {
  const Json* value = Find(request, field);
  if (value == nullptr) ThrowInvalid(field, "required");
  return *value;
}

// Where a number sits in its field, for messages: a scalar, entry [i] of a vector or entry [i][j]
// of a matrix. Formatted only when a message needs it (a request's numbers are read in bulk).
struct NumberPlace {
  int rank = 0;  // 0, 1 or 2
  std::size_t i = 0;
  std::size_t j = 0;
};

std::string Subject(NumberPlace place) {
  switch (place.rank) {
    case 1:
      return fmt::format("entry [{}] ", place.i);
    case 2:
      return fmt::format("entry [{}][{}] ", place.i, place.j);
    default:
      return "";
  }
}

// A finite double from a JSON number.
double NumberAt(const Json& value, std::string_view field, NumberPlace place) {
  if (!value.is_number()) [[unlikely]]
    ThrowInvalid(field,
                 fmt::format("{}must be a number (got {})", Subject(place), Describe(value)));
  const double x = value.get<double>();
  // JSON has no NaN or infinity literals, but an out-of-range literal such as 1e999 parses to inf.
  if (!std::isfinite(x)) [[unlikely]]
    ThrowInvalid(field, fmt::format("{}must be finite (got {})", Subject(place), FormatDouble(x)));
  return x;
}

long long IntegerValue(const Json& value,
                       std::string_view field,
                       long long lo,
                       long long hi,
                       std::string_view expected) {
  const auto fail = [&] {
    ThrowInvalid(field, fmt::format("must be {} (got {})", expected, Describe(value)));
  };
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (hi < 0 || u > static_cast<std::uint64_t>(hi)) fail();
    return static_cast<long long>(u);
  }
  if (value.is_number_integer()) {
    const auto i = value.get<std::int64_t>();
    if (i < lo || i > hi) fail();
    return i;
  }
  if (value.is_number_float()) {
    // Accept 3.0 for 3: some producers write every number as a float.
    const double x = value.get<double>();
    if (!std::isfinite(x) || std::floor(x) != x || x < static_cast<double>(lo) ||
        x > static_cast<double>(hi))
      fail();
    return static_cast<long long>(x);
  }
  fail();
  return 0;  // not reached
}

Eigen::VectorXd VectorValue(const Json& value, std::string_view field) {
  if (!value.is_array())
    ThrowInvalid(field, fmt::format("must be an array of numbers (got {})", Describe(value)));
  RequireEntriesAtMost(value.size(), kMaxVectorEntries, field);
  Eigen::VectorXd v(static_cast<Eigen::Index>(value.size()));
  for (std::size_t i = 0; i < value.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = NumberAt(value[i], field, {.rank = 1, .i = i});
  return v;
}

// Appends one UTF-8 sequence starting at s[i] to `out` if it is well formed (no overlong forms,
// no surrogates, at most U+10FFFF) and returns its length; returns 0 otherwise.
std::size_t CopyUtf8Sequence(std::string_view s, std::size_t i, std::string& out) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  std::size_t length = 0;
  std::uint32_t code = 0;
  if (c >= 0xC2 && c <= 0xDF) {
    length = 2;
    code = c & 0x1F;
  } else if (c >= 0xE0 && c <= 0xEF) {
    length = 3;
    code = c & 0x0F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    length = 4;
    code = c & 0x07;
  } else {
    return 0;
  }
  if (i + length > s.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3F);
  }
  const bool overlong = (length == 3 && code < 0x800) || (length == 4 && code < 0x10000);
  if (overlong || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF) return 0;
  out.append(s.substr(i, length));
  return length;
}

// Appends the JSON string literal of `s` to `out` (QuoteString).
void AppendQuoted(std::string& out, std::string_view s) {
  out += '"';
  for (std::size_t i = 0; i < s.size();) {
    // A run of bytes that need no escape is copied at once.
    std::size_t plain = i;
    while (plain < s.size()) {
      const auto c = static_cast<unsigned char>(s[plain]);
      if (c < 0x20 || c >= 0x80 || c == '"' || c == '\\') break;
      ++plain;
    }
    out.append(s.data() + i, plain - i);
    i = plain;
    if (i == s.size()) break;
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      const std::size_t length = CopyUtf8Sequence(s, i, out);
      if (length == 0) {
        out += "\\ufffd";  // the replacement character, for an invalid byte
        ++i;
      } else {
        i += length;
      }
      continue;
    }
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        fmt::format_to(std::back_inserter(out), FMT_COMPILE("\\u{:04x}"), c);
    }
    ++i;
  }
  out += '"';
}

// "{:.17g}" with the -0.0 rule (FormatDouble), appended.
void AppendDouble(std::string& out, double x) {
  // "-0" would be read back as the integer 0 by most parsers (nlohmann, Python), losing the sign.
  if (x == 0.0 && std::signbit(x)) {
    out += "-0.0";
    return;
  }
  fmt::format_to(std::back_inserter(out), FMT_COMPILE("{:.17g}"), x);
}

// Serializer state: `field` is the top-level key being written (named in NonFiniteOutput), `steps`
// the position below it (rendered "[0][1]" or ".key" only for a message).
struct Writer {
  struct Step {
    const std::string* key = nullptr;  // an object member, or else
    std::size_t index = 0;             // an array entry
  };

  std::string out;
  std::string field;
  std::vector<Step> steps;
  int max_depth = 128;

  std::string Path() const {
    std::string path;
    for (const Step& step : steps)
      path += step.key != nullptr ? fmt::format(".{}", *step.key) : fmt::format("[{}]", step.index);
    return path;
  }

  void Write(const Json& value, int depth) {
    if (depth > max_depth) [[unlikely]]
      throw std::invalid_argument(fmt::format("nested deeper than {} levels", max_depth));
    switch (value.type()) {
      case Json::value_t::null:
        out += "null";
        return;
      case Json::value_t::boolean:
        out += value.get<bool>() ? "true" : "false";
        return;
      case Json::value_t::number_integer:
        fmt::format_to(std::back_inserter(out), FMT_COMPILE("{}"), value.get<std::int64_t>());
        return;
      case Json::value_t::number_unsigned:
        fmt::format_to(std::back_inserter(out), FMT_COMPILE("{}"), value.get<std::uint64_t>());
        return;
      case Json::value_t::number_float:
        WriteDouble(value.get<double>());
        return;
      case Json::value_t::string:
        AppendQuoted(out, value.get_ref<const std::string&>());
        return;
      case Json::value_t::array:
        WriteArray(value, depth);
        return;
      case Json::value_t::object:
        WriteObject(value, depth);
        return;
      default:  // binary and discarded values never come out of the parser
        out += "null";
        return;
    }
  }

  void WriteDouble(double x) {
    if (!std::isfinite(x)) [[unlikely]] {
      const std::string path = Path();
      const std::string where = path.empty() ? "output" : fmt::format("output entry {}", path);
      throw NonFiniteOutput(
          field, fmt::format("{}: {} is not finite (got {})", field.empty() ? "value" : field,
                             where, FormatDouble(x)));
    }
    AppendDouble(out, x);
  }

  void WriteArray(const Json& value, int depth) {
    out += '[';
    steps.push_back({});
    std::size_t i = 0;
    for (const Json& item : value) {
      if (i > 0) out += ',';
      steps.back().index = i++;
      Write(item, depth + 1);
    }
    steps.pop_back();
    out += ']';
  }

  // One member: its key, and the value with `key` as the field (top level) or the next step.
  void WriteMember(const std::string& key, const Json& item, int depth) {
    AppendQuoted(out, key);
    out += ':';
    if (depth == 0) {
      field = key;
      Write(item, depth + 1);
    } else {
      steps.push_back({.key = &key});
      Write(item, depth + 1);
      steps.pop_back();
    }
  }

  void WriteObject(const Json& value, int depth) {
    out += '{';
    bool first = true;
    for (const auto& [key, item] : value.items()) {
      if (!first) out += ',';
      first = false;
      WriteMember(key, item, depth);
    }
    out += '}';
  }
};

// The fast reader of ParseJsonFast: a recursive descent over the JSON grammar (RFC 8259) that
// builds what nlohmann's parser builds, and gives up (false) on whatever it does not handle
// itself, leaving that line to Json::parse. Strings: ASCII 0x20..0x7e without '\' only. Numbers:
// integers as nlohmann stores them (no '-': unsigned; '-': signed; beyond 64 bits: given up),
// others by std::from_chars, which rounds correctly like the strtod nlohmann calls (out of range,
// underflow included: given up). Objects: operator[] per member, as nlohmann's DOM parser does (a
// repeated key keeps its first place and takes the last value). A line beyond the shape limits
// (kMaxLineNesting, kMaxLineContainers, kMaxObjectMembers) is given up too, so that the caller's
// check of the shape names the limit.
class FastReader {
 public:
  explicit FastReader(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  bool Document(Json& out) {
    SkipSpace();
    if (!Value(out)) return false;
    SkipSpace();
    return p_ == end_;
  }

 private:
  void SkipSpace() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }

  bool Literal(std::string_view word) {
    if (static_cast<std::size_t>(end_ - p_) < word.size() ||
        std::string_view(p_, word.size()) != word)
      return false;
    p_ += word.size();
    return true;
  }

  bool Value(Json& out) {
    if (p_ == end_) return false;
    switch (*p_) {
      case '{':
      case '[': {
        if (depth_ == kMaxLineNesting || containers_ == kMaxLineContainers) return false;
        ++depth_;
        ++containers_;
        const bool read = *p_ == '{' ? Object(out) : Array(out);
        --depth_;
        return read;
      }
      case '"': {
        std::string_view text;
        if (!String(text)) return false;
        out = std::string(text);
        return true;
      }
      case 't':
        out = true;
        return Literal("true");
      case 'f':
        out = false;
        return Literal("false");
      case 'n':
        out = nullptr;
        return Literal("null");
      default:
        return Number(out);
    }
  }

  bool String(std::string_view& text) {
    const char* start = ++p_;  // past the opening quote
    while (p_ != end_) {
      const auto c = static_cast<unsigned char>(*p_);
      if (c == '"') {
        text = std::string_view(start, static_cast<std::size_t>(p_ - start));
        ++p_;
        return true;
      }
      if (c < 0x20 || c >= 0x7f || c == '\\') return false;
      ++p_;
    }
    return false;
  }

  static bool IsDigit(char c) { return c >= '0' && c <= '9'; }

  bool Number(Json& out) {
    const char* start = p_;
    const bool negative = *p_ == '-';
    if (negative) ++p_;
    if (p_ == end_ || !IsDigit(*p_)) return false;
    if (*p_ == '0') {
      ++p_;
    } else {
      while (p_ != end_ && IsDigit(*p_)) ++p_;
    }
    bool integral = true;
    if (p_ != end_ && *p_ == '.') {
      integral = false;
      ++p_;
      if (p_ == end_ || !IsDigit(*p_)) return false;
      while (p_ != end_ && IsDigit(*p_)) ++p_;
    }
    if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
      integral = false;
      ++p_;
      if (p_ != end_ && (*p_ == '+' || *p_ == '-')) ++p_;
      if (p_ == end_ || !IsDigit(*p_)) return false;
      while (p_ != end_ && IsDigit(*p_)) ++p_;
    }
    if (integral) {
      if (negative) {
        std::int64_t i = 0;
        const auto [end, ec] = std::from_chars(start, p_, i);
        if (ec != std::errc() || end != p_) return false;
        out = i;
      } else {
        std::uint64_t u = 0;
        const auto [end, ec] = std::from_chars(start, p_, u);
        if (ec != std::errc() || end != p_) return false;
        out = u;
      }
      return true;
    }
    double x = 0.0;
    const auto [end, ec] = std::from_chars(start, p_, x);
    if (ec != std::errc() || end != p_ || !std::isfinite(x)) return false;
    // A literal that underflows to zero or to a subnormal is left to strtod's rounding.
    if (x == 0.0 || std::abs(x) < std::numeric_limits<double>::min()) {
      for (const char* q = start; q != p_ && *q != 'e' && *q != 'E'; ++q)
        if (*q >= '1' && *q <= '9') return false;
    }
    out = x;
    return true;
  }

  // The entries go on a stack shared by every array of the line and are moved into an array of
  // the right size at its ']' (one allocation per array).
  bool Array(Json& out) {
    ++p_;  // '['
    SkipSpace();
    if (p_ != end_ && *p_ == ']') {
      ++p_;
      out = Json::array();
      return true;
    }
    const std::size_t mark = stack_.size();
    for (;;) {
      SkipSpace();
      Json item;  // (not on the stack yet: the entries of a nested array may move it)
      if (!Value(item)) return false;
      stack_.push_back(std::move(item));
      SkipSpace();
      if (p_ == end_) return false;
      if (*p_ == ',') {
        ++p_;
        continue;
      }
      if (*p_ != ']') return false;
      ++p_;
      Json::array_t items;
      items.reserve(stack_.size() - mark);
      for (std::size_t i = mark; i < stack_.size(); ++i) items.push_back(std::move(stack_[i]));
      stack_.resize(mark);
      out = std::move(items);
      return true;
    }
  }

  bool Object(Json& out) {
    ++p_;  // '{'
    out = Json::object();
    SkipSpace();
    if (p_ != end_ && *p_ == '}') {
      ++p_;
      return true;
    }
    for (std::size_t members = 0;; ++members) {
      if (members == kMaxObjectMembers) return false;
      SkipSpace();
      std::string_view key;
      if (p_ == end_ || *p_ != '"' || !String(key)) return false;
      SkipSpace();
      if (p_ == end_ || *p_ != ':') return false;
      ++p_;
      SkipSpace();
      Json value;
      if (!Value(value)) return false;
      out[std::string(key)] = std::move(value);
      SkipSpace();
      if (p_ == end_) return false;
      if (*p_ == ',') {
        ++p_;
        continue;
      }
      if (*p_ != '}') return false;
      ++p_;
      return true;
    }
  }

  const char* p_;
  const char* end_;
  int depth_ = 0;
  std::size_t containers_ = 0;
  std::vector<Json> stack_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Limits.

void RequireEntriesAtMost(std::size_t count, std::size_t limit, std::string_view field) {
  if (count > limit)
    ThrowInvalid(field, fmt::format("has {} entries, more than the limit {}", count, limit));
}

// ---------------------------------------------------------------------------------------------
// Parsing.

bool ParseJsonFast(std::string_view line, Json& out) {
  FastReader reader(line);
  return reader.Document(out);
}

Json ParseJson(std::string_view line) {
  Json value;
  if (ParseJsonFast(line, value)) return value;
  return Json::parse(line.data(), line.data() + line.size());
}

// ---------------------------------------------------------------------------------------------
// Readers.

bool Has(const Json& request, std::string_view field) {
  return Find(request, field) != nullptr;
}

double ReadDouble(const Json& request, std::string_view field) {
  return NumberAt(Require(request, field), field, {});
}

double ReadDouble(const Json& request, std::string_view field, double fallback) {
  const Json* value = Find(request, field);
  return value == nullptr ? fallback : NumberAt(*value, field, {});
}

std::optional<double> ReadOptionalDouble(const Json& request, std::string_view field) {
  const Json* value = Find(request, field);
  if (value == nullptr) return std::nullopt;
  return NumberAt(*value, field, {});
}

long long ReadInteger(
    const Json& request, std::string_view field, long long fallback, long long lo, long long hi) {
  const Json* value = Find(request, field);
  if (value == nullptr) return fallback;
  return IntegerValue(*value, field, lo, hi, fmt::format("an integer in [{}, {}]", lo, hi));
}

std::size_t ReadCount(const Json& request, std::string_view field, std::size_t fallback) {
  const Json* value = Find(request, field);
  if (value == nullptr) return fallback;
  return static_cast<std::size_t>(
      IntegerValue(*value, field, 0, kMaxExactInteger, "a non-negative integer"));
}

int ReadInt(const Json& request, std::string_view field, int fallback) {
  return static_cast<int>(ReadInteger(request, field, fallback, std::numeric_limits<int>::min(),
                                      std::numeric_limits<int>::max()));
}

std::string ReadString(const Json& request, std::string_view field) {
  const Json& value = Require(request, field);
  if (!value.is_string())
    ThrowInvalid(field, fmt::format("must be a string (got {})", Describe(value)));
  return value.get<std::string>();
}

std::string ReadString(const Json& request, std::string_view field, std::string_view fallback) {
  return Has(request, field) ? ReadString(request, field) : std::string(fallback);
}

Eigen::VectorXd ReadVector(const Json& request, std::string_view field) {
  return VectorValue(Require(request, field), field);
}

Eigen::VectorXd ReadVector(const Json& request,
                           std::string_view field,
                           const Eigen::VectorXd& fallback) {
  const Json* value = Find(request, field);
  return value == nullptr ? fallback : VectorValue(*value, field);
}

Eigen::MatrixXd ReadMatrix(const Json& request, std::string_view field) {
  const Json& value = Require(request, field);
  if (!value.is_array())
    ThrowInvalid(field, fmt::format("must be an array of rows, each an array of numbers (got {})",
                                    Describe(value)));
  const std::size_t rows = value.size();
  if (rows == 0) return Eigen::MatrixXd(0, 0);
  std::size_t cols = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    const Json& row = value[i];
    if (!row.is_array())
      ThrowInvalid(field,
                   fmt::format("row [{}] must be an array of numbers (got {})", i, Describe(row)));
    if (i == 0) cols = row.size();
    if (row.size() != cols)
      ThrowInvalid(field, fmt::format("row [{}] has {} entries, expected {} like row [0] (ragged "
                                      "rows)",
                                      i, row.size(), cols));
  }
  // rows ≤ kMaxLineContainers and cols ≤ the line's length: the product does not overflow.
  if (rows * cols > kMaxMatrixEntries)
    ThrowInvalid(field, fmt::format("has {} entries ({} rows of {}), more than the limit {}",
                                    rows * cols, rows, cols, kMaxMatrixEntries));
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i) {
    const Json& row = value[i];
    for (std::size_t j = 0; j < cols; ++j)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          NumberAt(row[j], field, {.rank = 2, .i = i, .j = j});
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Writers.

Json ToJson(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

Json ToJson(const Eigen::MatrixXd& m) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(std::move(row));
  }
  return out;
}

Json ToJson(const std::vector<std::size_t>& v) {
  Json out = Json::array();
  for (const std::size_t i : v) out.push_back(static_cast<std::uint64_t>(i));
  return out;
}

std::string FormatDouble(double x) {
  std::string out;
  AppendDouble(out, x);
  return out;
}

std::string QuoteString(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  AppendQuoted(out, s);
  return out;
}

std::string Serialize(const Json& value, int max_depth) {
  Writer writer{.out = {}, .field = {}, .steps = {}, .max_depth = max_depth};
  writer.Write(value, 0);
  return std::move(writer.out);
}

std::string SerializeResponse(const Json& id, const Json& results) {
  static const std::string kId = "id";
  Writer writer{.out = {}, .field = {}, .steps = {}, .max_depth = 128};
  writer.out += '{';
  writer.WriteMember(kId, id, 0);
  writer.out += ",\"ok\":true";
  for (const auto& [key, item] : results.items()) {
    writer.out += ',';
    writer.WriteMember(key, item, 0);
  }
  writer.out += '}';
  return std::move(writer.out);
}

std::string Describe(const Json& value) {
  constexpr std::size_t kMaxShown = 40;
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return value.get<bool>() ? "boolean true" : "boolean false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return fmt::format("number {}", Serialize(value));
    case Json::value_t::number_float:
      return fmt::format("number {}", FormatDouble(value.get<double>()));
    case Json::value_t::string: {
      const auto& s = value.get_ref<const std::string&>();
      if (s.size() <= kMaxShown) return fmt::format("string {}", QuoteString(s));
      return fmt::format("string {}...", QuoteString(s.substr(0, kMaxShown)));
    }
    case Json::value_t::array:
      return fmt::format("array of size {}", value.size());
    case Json::value_t::object:
      return "object";
    default:
      return "a non-JSON value";
  }
}

}  // namespace mnemo::oracle
