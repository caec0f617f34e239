#include "cli/oracle/json_io.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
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

// A finite double from a JSON number; `where` is "" for a scalar, "entry [i]" inside arrays.
double NumberAt(const Json& value, std::string_view field, std::string_view where) {
  const std::string subject = where.empty() ? "" : fmt::format("{} ", where);
  if (!value.is_number())
    ThrowInvalid(field, fmt::format("{}must be a number (got {})", subject, Describe(value)));
  const double x = value.get<double>();
  // JSON has no NaN or infinity literals, but an out-of-range literal such as 1e999 parses to inf.
  if (!std::isfinite(x))
    ThrowInvalid(field, fmt::format("{}must be finite (got {})", subject, FormatDouble(x)));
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
  Eigen::VectorXd v(static_cast<Eigen::Index>(value.size()));
  for (std::size_t i = 0; i < value.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = NumberAt(value[i], field, fmt::format("entry [{}]", i));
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

// Serializer state: `field` is the top-level key being written (named in NonFiniteOutput), `path`
// the position below it ("[0][1]").
struct Writer {
  std::string out;
  std::string field;
  std::string path;
  int max_depth;

  void Write(const Json& value, int depth) {
    if (depth > max_depth)
      throw std::invalid_argument(fmt::format("nested deeper than {} levels", max_depth));
    switch (value.type()) {
      case Json::value_t::null:
        out += "null";
        return;
      case Json::value_t::boolean:
        out += value.get<bool>() ? "true" : "false";
        return;
      case Json::value_t::number_integer:
        out += fmt::format("{}", value.get<std::int64_t>());
        return;
      case Json::value_t::number_unsigned:
        out += fmt::format("{}", value.get<std::uint64_t>());
        return;
      case Json::value_t::number_float:
        WriteDouble(value.get<double>());
        return;
      case Json::value_t::string:
        out += QuoteString(value.get_ref<const std::string&>());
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
    if (!std::isfinite(x)) {
      const std::string where = path.empty() ? "output" : fmt::format("output entry {}", path);
      throw NonFiniteOutput(
          field, fmt::format("{}: {} is not finite (got {})", field.empty() ? "value" : field,
                             where, FormatDouble(x)));
    }
    out += FormatDouble(x);
  }

  void WriteArray(const Json& value, int depth) {
    out += '[';
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (i > 0) out += ',';
      const std::size_t mark = path.size();
      path += fmt::format("[{}]", i);
      Write(value[i], depth + 1);
      path.resize(mark);
    }
    out += ']';
  }

  void WriteObject(const Json& value, int depth) {
    out += '{';
    bool first = true;
    for (const auto& [key, item] : value.items()) {
      if (!first) out += ',';
      first = false;
      out += QuoteString(key);
      out += ':';
      const std::size_t mark = path.size();
      if (depth == 0) {
        field = key;
      } else {
        path += fmt::format(".{}", key);
      }
      Write(item, depth + 1);
      path.resize(mark);
    }
    out += '}';
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Readers.

bool Has(const Json& request, std::string_view field) {
  return Find(request, field) != nullptr;
}

double ReadDouble(const Json& request, std::string_view field) {
  return NumberAt(Require(request, field), field, "");
}

double ReadDouble(const Json& request, std::string_view field, double fallback) {
  const Json* value = Find(request, field);
  return value == nullptr ? fallback : NumberAt(*value, field, "");
}

std::optional<double> ReadOptionalDouble(const Json& request, std::string_view field) {
  const Json* value = Find(request, field);
  if (value == nullptr) return std::nullopt;
  return NumberAt(*value, field, "");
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
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          NumberAt(value[i][j], field, fmt::format("entry [{}][{}]", i, j));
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
  // "-0" would be read back as the integer 0 by most parsers (nlohmann, Python), losing the sign.
  if (x == 0.0 && std::signbit(x)) return "-0.0";
  return fmt::format("{:.17g}", x);
}

std::string QuoteString(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (std::size_t i = 0; i < s.size();) {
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
        if (c < 0x20) {
          out += fmt::format("\\u{:04x}", c);
        } else {
          out += static_cast<char>(c);
        }
    }
    ++i;
  }
  out += '"';
  return out;
}

std::string Serialize(const Json& value, int max_depth) {
  Writer writer{.out = {}, .field = {}, .path = {}, .max_depth = max_depth};
  writer.Write(value, 0);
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
