#include "envs/options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

// Parses a whole word as a double ("inf", "-inf" included); false if it is not one. A literal
// beyond the double range ("1e400") is refused naming `name`, not read as ±inf.
bool ParseNumber(const std::string& name, const std::string& word, double* out) {
  if (word.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(word.c_str(), &end);
  if (end != word.c_str() + word.size()) return false;
  if (errno == ERANGE && std::isinf(x))
    ThrowInvalid(name, "'" + word + "' is out of the range of a double (largest: " +
                           FormatNumber(std::numeric_limits<double>::max()) + ")");
  *out = x;
  return true;
}

}  // namespace

Options Options::Parse(const std::vector<std::string>& assignments) {
  Options options;
  for (const std::string& word : assignments) {
    const auto eq = word.find('=');
    if (eq == std::string::npos || eq == 0)
      ThrowInvalid("option", "expected name=value (got '" + word + "')");
    const std::string name = word.substr(0, eq), text = word.substr(eq + 1);
    double x = 0.0;
    if (text == "true" || text == "True") {
      options.Set(name, true);
    } else if (text == "false" || text == "False") {
      options.Set(name, false);
    } else if (ParseNumber(name, text, &x)) {
      options.Set(name, x);
    } else if (const auto comma = text.find(','); comma != std::string::npos) {
      Range r;
      if (!ParseNumber(name, text.substr(0, comma), &r.low) ||
          !ParseNumber(name, text.substr(comma + 1), &r.high))
        ThrowInvalid(name, "expected a range low,high (got '" + text + "')");
      options.Set(name, r);
    } else {
      options.Set(name, text);
    }
  }
  return options;
}

std::string ToString(const OptionValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const double* d = std::get_if<double>(&value)) return FormatNumber(*d);
  if (const std::string* s = std::get_if<std::string>(&value)) return "'" + *s + "'";
  const Range& r = std::get<Range>(value);
  return "(" + FormatNumber(r.low) + ", " + FormatNumber(r.high) + ")";
}

const OptionValue* OptionReader::Find(const std::string& name) {
  known_.insert(name);
  const auto it = options_.values().find(name);
  return it == options_.values().end() ? nullptr : &it->second;
}

void OptionReader::WrongKind(const std::string& name, const char* expected) const {
  ThrowInvalid(env_id_ + " option " + name, std::string("expected ") + expected + " (got " +
                                                ToString(options_.values().at(name)) + ")");
}

void OptionReader::Read(const std::string& name, double* out) {
  const OptionValue* v = Find(name);
  if (v == nullptr) return;
  const double* d = std::get_if<double>(v);
  if (d == nullptr) WrongKind(name, "a number");
  // No task documents an infinite scalar option (ranges take ±inf, see Read(Range)); inf would
  // only turn the return into ±inf or NaN.
  if (!std::isfinite(*d)) WrongKind(name, "a finite number");
  *out = *d;
}

void OptionReader::Read(const std::string& name, bool* out) {
  const OptionValue* v = Find(name);
  if (v == nullptr) return;
  const bool* b = std::get_if<bool>(v);
  if (b == nullptr) WrongKind(name, "true or false");
  *out = *b;
}

void OptionReader::Read(const std::string& name, int* out) {
  const OptionValue* v = Find(name);
  if (v == nullptr) return;
  const double* d = std::get_if<double>(v);
  if (d == nullptr || *d != std::floor(*d) || std::abs(*d) > 1e9) WrongKind(name, "an integer");
  *out = static_cast<int>(*d);
}

void OptionReader::Read(const std::string& name, std::string* out) {
  const OptionValue* v = Find(name);
  if (v == nullptr) return;
  const std::string* s = std::get_if<std::string>(v);
  if (s == nullptr) WrongKind(name, "a string");
  *out = *s;
}

void OptionReader::Read(const std::string& name, Range* out) {
  const OptionValue* v = Find(name);
  if (v == nullptr) return;
  const Range* r = std::get_if<Range>(v);
  if (r == nullptr) WrongKind(name, "a range (low, high)");
  if (std::isnan(r->low) || std::isnan(r->high) || r->low > r->high)
    WrongKind(name, "a range with low <= high");
  *out = *r;
}

void OptionReader::Finish() const {
  for (const auto& [name, value] : options_.values()) {
    if (known_.count(name)) continue;
    std::string valid;
    for (const std::string& k : known_) valid += (valid.empty() ? "" : ", ") + k;
    ThrowInvalid(env_id_ + " option " + name,
                 "unknown option (got " + ToString(value) + "); valid options: " + valid);
  }
}

}  // namespace mnemo::envs
