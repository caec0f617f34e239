// The keyword options of a task, as Gymnasium's constructor arguments: make("Hopper-v4",
// {{"terminate_when_unhealthy", false}, {"healthy_z_range", Range{0.5, 2.0}}}).
// A task reads each option it knows through an OptionReader, which records every name it asks for;
// Finish() then rejects any option the task did not ask for, listing the valid ones, and a value of
// the wrong kind is rejected naming the option and the value.
#pragma once

#include <map>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace mnemo::envs {

// A closed interval option such as healthy_z_range = (0.7, inf).
struct Range {
  double low = 0.0, high = 0.0;
  bool ContainsOpen(double x) const { return low < x && x < high; }      // low < x < high
  bool ContainsClosed(double x) const { return low <= x && x <= high; }  // low ≤ x ≤ high
};

using OptionValue = std::variant<bool, double, std::string, Range>;

class Options {
 public:
  Options() = default;
  Options(std::initializer_list<std::pair<const std::string, OptionValue>> values)
      : values_(values) {}

  void Set(const std::string& name, OptionValue value) { values_[name] = std::move(value); }
  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  const std::map<std::string, OptionValue>& values() const { return values_; }

  // From command-line "name=value" words: true/false → bool, "a,b" → Range (inf, -inf allowed),
  // a number → double, anything else → string. A number beyond the double range (1e400) throws
  // InvalidArgument naming the option rather than becoming ±inf.
  static Options Parse(const std::vector<std::string>& assignments);

 private:
  std::map<std::string, OptionValue> values_;
};

std::string ToString(const OptionValue& value);

class OptionReader {
 public:
  OptionReader(const Options& options, std::string env_id)
      : options_(options), env_id_(std::move(env_id)) {}

  // Each overwrites *out with the option's value if given (else keeps the default in *out).
  // A scalar number must be finite (NaN and ±inf are refused naming the option); a Range's ends
  // may be ±inf (healthy_z_range = 0.7,inf).
  void Read(const std::string& name, double* out);
  void Read(const std::string& name, bool* out);
  void Read(const std::string& name, int* out);  // a double with an integral value
  void Read(const std::string& name, std::string* out);
  void Read(const std::string& name, Range* out);
  // Marks a name as valid without reading it (an option consumed elsewhere, e.g. by make()).
  void Accept(const std::string& name) { known_.insert(name); }

  // Throws InvalidArgument naming the first unknown option and listing the valid ones.
  void Finish() const;

 private:
  const OptionValue* Find(const std::string& name);
  [[noreturn]] void WrongKind(const std::string& name, const char* expected) const;

  const Options& options_;
  std::string env_id_;
  std::set<std::string> known_;
};

}  // namespace mnemo::envs
