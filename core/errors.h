// Error handling of the Mnemo testbed, in three tiers (ARCHITECTURE.md, Conventions), shared by
// every layer:
//   1. a broken internal invariant aborts:                 MNEMO_CHECK(cond) << ...
//      (never reachable from well-formed user input: that is tier 2 or 3);
//   2. bad user input throws mnemo::InvalidArgument, whose message names the field and the value;
//   3. numerical outcomes (non-convergence, underflow, a NaN in a rollout) come back in a result or
//      status object, never as silent garbage. SimulationError is the one exception type of this
//      tier: a physics engine's fatal error, after which the env must be reset.
#pragma once

#include <Eigen/Core>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mnemo {

// Bad user input. what() reads "<field>: <problem> (got <value>)".
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A simulator reported a fatal error (MuJoCo's mju_user_error): the env's state is no longer
// usable; reset it.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
[[noreturn]] void CheckFailed(const char* file,
                              int line,
                              const char* condition,
                              const std::string& detail);

// Collects an optional streamed detail for MNEMO_CHECK, then aborts in its destructor.
class CheckMessage {
 public:
  CheckMessage(const char* file, int line, const char* condition)
      : file_(file), line_(line), condition_(condition) {}
  [[noreturn]] ~CheckMessage() { CheckFailed(file_, line_, condition_, stream_.str()); }
  std::ostringstream& stream() { return stream_; }

 private:
  const char* file_;
  int line_;
  const char* condition_;
  std::ostringstream stream_;
};
}  // namespace internal

// Always-on internal invariant: prints file, line, condition and detail to stderr, then aborts.
#define MNEMO_CHECK(condition) \
  if (condition) {             \
  } else                       \
    ::mnemo::internal::CheckMessage(__FILE__, __LINE__, #condition).stream()

// Throws InvalidArgument("<field>: <problem>").
[[noreturn]] void ThrowInvalid(std::string_view field, std::string_view problem);

// Formats a double with 17 significant digits (round-trips exactly), for messages.
std::string FormatNumber(double x);

// Runs `validate` (e.g. a nested options struct's Validate) and re-throws its InvalidArgument with
// "<prefix>." in front of the field it names.
template <class F>
void WithFieldPrefix(const std::string& prefix, F&& validate) {
  try {
    validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(prefix + "." + e.what());
  }
}

// Input validation helpers. Each throws InvalidArgument naming `field` and the offending value.
void RequireFinite(double x, std::string_view field);
void RequireFinite(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field);
void RequirePositive(double x, std::string_view field);                       // finite and > 0
void RequireNonNegative(double x, std::string_view field);                    // finite and >= 0
void RequireInRange(double x, double lo, double hi, std::string_view field);  // lo <= x <= hi
void RequireAllPositive(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field);
void RequireAllNonNegative(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field);
void RequireSize(Eigen::Index actual, Eigen::Index expected, std::string_view field);
void RequireNonEmpty(Eigen::Index size, std::string_view field);
int RequireAtLeastOne(int n, std::string_view field);  // a dimension or count: returns n if >= 1

// The tolerance rule for probability vectors: every entry finite and >= 0, and |Σ p − 1| <= tol,
// ABSOLUTE, with tol = 1e-9 by default. That is tight for doubles (a sum of n doubles each within
// one ulp errs by about n · 1.1e-16) but far tighter than float32 (ε = 1.2e-7): a caller holding
// float32 probabilities (the agents' networks) must widen them to double and renormalise (divide
// by their double sum) before calling an operator of reference/, or pass its own tol.
inline constexpr double kProbabilitySumTolerance = 1e-9;
void RequireProbabilityVector(const Eigen::Ref<const Eigen::VectorXd>& p,
                              std::string_view field,
                              double tol = kProbabilitySumTolerance);

}  // namespace mnemo
