#include "agents/train/config_values.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

#include "core/errors.h"

namespace mnemo::agents::config_values {
namespace {

[[noreturn]] void Bad(const std::string& key, std::string_view problem, const YAML::Node& node) {
  ThrowInvalid(key, std::string(problem) + " (got " + Describe(node) + ")");
}

// Parses all of `text` as a double; nullopt unless the whole text is a number.
std::optional<double> ParseDouble(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;  // from_chars refuses a leading '+'
  double x = 0.0;
  const auto r = std::from_chars(first, last, x);
  if (r.ec != std::errc() || r.ptr != last) return std::nullopt;
  return x;
}

}  // namespace

std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return node.Scalar().empty() ? "an empty string" : node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

std::string Scalar(const YAML::Node& node, const std::string& key, std::string_view what) {
  if (!node.IsDefined() || !node.IsScalar()) Bad(key, "expected " + std::string(what), node);
  return node.Scalar();
}

double Number(const YAML::Node& node, const std::string& key) {
  const std::string text = Scalar(node, key, "a number");
  if (const auto x = ParseDouble(text)) return *x;
  // YAML's spellings of infinity and NaN, so that validation (not the parser) names the problem
  if (text == ".inf" || text == ".Inf" || text == "+.inf")
    return std::numeric_limits<double>::infinity();
  if (text == "-.inf" || text == "-.Inf") return -std::numeric_limits<double>::infinity();
  if (text == ".nan" || text == ".NaN") return std::numeric_limits<double>::quiet_NaN();
  Bad(key, "not a number", node);
}

std::int64_t Int64(const YAML::Node& node, const std::string& key) {
  const std::string text = Scalar(node, key, "an integer");
  std::int64_t v = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  if (const auto r = std::from_chars(first, last, v); r.ec == std::errc() && r.ptr == last)
    return v;
  // "1e6", "2.0e4": accepted when integral and in range
  if (const auto x = ParseDouble(text)) {
    if (std::isfinite(*x) && std::floor(*x) == *x && std::fabs(*x) < 9.0e18)
      return static_cast<std::int64_t>(*x);
  }
  Bad(key, "not an integer", node);
}

int Int(const YAML::Node& node, const std::string& key) {
  const std::int64_t v = Int64(node, key);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    Bad(key, "out of the range of an int", node);
  return static_cast<int>(v);
}

std::uint64_t Uint64(const YAML::Node& node, const std::string& key) {
  const std::string text = Scalar(node, key, "a non-negative integer");
  std::uint64_t v = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  if (const auto r = std::from_chars(first, last, v); r.ec == std::errc() && r.ptr == last)
    return v;
  const std::int64_t s = Int64(node, key);  // "1e6"; negative values end below
  if (s < 0) Bad(key, "must be >= 0", node);
  return static_cast<std::uint64_t>(s);
}

std::size_t Size(const YAML::Node& node, const std::string& key) {
  return static_cast<std::size_t>(Uint64(node, key));
}

bool Bool(const YAML::Node& node, const std::string& key) {
  const std::string text = Scalar(node, key, "true or false");
  if (text == "true") return true;
  if (text == "false") return false;
  Bad(key, "must be true or false", node);
}

std::string String(const YAML::Node& node, const std::string& key) {
  return Scalar(node, key, "a string");
}

std::vector<int> IntList(const YAML::Node& node, const std::string& key) {
  if (!node.IsDefined() || !node.IsSequence())
    Bad(key, "expected a list of integers such as [256, 256]", node);
  std::vector<int> out;
  for (std::size_t i = 0; i < node.size(); ++i)
    out.push_back(Int(node[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

std::optional<double> OptionalNumber(const YAML::Node& node, const std::string& key) {
  if (node.IsDefined() && node.IsNull()) return std::nullopt;
  if (node.IsScalar() && (node.Scalar() == "null" || node.Scalar() == "~")) return std::nullopt;
  return Number(node, key);
}

std::string FormatNumber(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest text that round-trips
  std::string s(buf, r.ptr);
  // keep it a float in YAML's eyes too ("1" would do for us, but "1.0" reads better for a rate)
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
std::string FormatInt(std::int64_t x) {
  return std::to_string(x);
}
std::string FormatUint(std::uint64_t x) {
  return std::to_string(x);
}
std::string FormatBool(bool b) {
  return b ? "true" : "false";
}
std::string FormatString(const std::string& s) {
  YAML::Emitter out;
  out << s;
  return out.c_str();
}
std::string FormatIntList(const std::vector<int>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}
std::string FormatOptionalNumber(const std::optional<double>& x) {
  return x ? FormatNumber(*x) : "null";
}

const char* EvictionName(Eviction e) {
  return e == Eviction::kFifo ? "fifo" : "reservoir";
}

Eviction ParseEviction(const std::string& name, const std::string& key) {
  if (name == "fifo") return Eviction::kFifo;
  if (name == "reservoir") return Eviction::kReservoir;
  ThrowInvalid(key, "unknown eviction, expected fifo or reservoir (got " + name + ")");
}

}  // namespace mnemo::agents::config_values
