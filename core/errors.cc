#include "core/errors.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace mnemo {
namespace internal {
void CheckFailed(const char* file, int line, const char* condition, const std::string& detail) {
  std::fprintf(stderr, "MNEMO_CHECK failed at %s:%d: %s %s\n", file, line, condition,
               detail.c_str());
  std::abort();
}
}  // namespace internal

void ThrowInvalid(std::string_view field, std::string_view problem) {
  std::string message(field);
  message += ": ";
  message += problem;
  throw InvalidArgument(message);
}

std::string FormatNumber(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

namespace {
std::string Where(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Index i, Eigen::Index j) {
  return x.cols() == 1 ? "[" + std::to_string(i) + "]"
                       : "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
}
}  // namespace

void RequireFinite(double x, std::string_view field) {
  if (!std::isfinite(x)) ThrowInvalid(field, "must be finite (got " + FormatNumber(x) + ")");
}

void RequireFinite(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field) {
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      if (!std::isfinite(x(i, j)))
        ThrowInvalid(field, "entry " + Where(x, i, j) + " must be finite (got " +
                                FormatNumber(x(i, j)) + ")");
}

void RequirePositive(double x, std::string_view field) {
  if (!std::isfinite(x) || !(x > 0.0))
    ThrowInvalid(field, "must be finite and > 0 (got " + FormatNumber(x) + ")");
}

void RequireNonNegative(double x, std::string_view field) {
  if (!std::isfinite(x) || !(x >= 0.0))
    ThrowInvalid(field, "must be finite and >= 0 (got " + FormatNumber(x) + ")");
}

void RequireInRange(double x, double lo, double hi, std::string_view field) {
  if (!std::isfinite(x) || !(x >= lo && x <= hi))
    ThrowInvalid(field, "must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "] (got " +
                            FormatNumber(x) + ")");
}

namespace {
template <typename Pred>
void RequireEach(const Eigen::Ref<const Eigen::MatrixXd>& x,
                 std::string_view field,
                 std::string_view what,
                 Pred ok) {
  RequireFinite(x, field);
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      if (!ok(x(i, j)))
        ThrowInvalid(field, "entry " + Where(x, i, j) + " must be " + std::string(what) + " (got " +
                                FormatNumber(x(i, j)) + ")");
}
}  // namespace

void RequireAllPositive(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field) {
  RequireEach(x, field, "> 0", [](double v) { return v > 0.0; });
}

void RequireAllNonNegative(const Eigen::Ref<const Eigen::MatrixXd>& x, std::string_view field) {
  RequireEach(x, field, ">= 0", [](double v) { return v >= 0.0; });
}

void RequireSize(Eigen::Index actual, Eigen::Index expected, std::string_view field) {
  if (actual != expected)
    ThrowInvalid(field,
                 "has size " + std::to_string(actual) + ", expected " + std::to_string(expected));
}

void RequireNonEmpty(Eigen::Index size, std::string_view field) {
  if (size == 0) ThrowInvalid(field, "must not be empty");
}

int RequireAtLeastOne(int n, std::string_view field) {
  if (n < 1) ThrowInvalid(field, "must be >= 1 (got " + std::to_string(n) + ")");
  return n;
}

void RequireProbabilityVector(const Eigen::Ref<const Eigen::VectorXd>& p,
                              std::string_view field,
                              double tol) {
  RequireNonEmpty(p.size(), field);
  RequireAllNonNegative(p, field);
  const double total = p.sum();
  if (std::abs(total - 1.0) > tol)
    ThrowInvalid(field, "must sum to 1 within " + FormatNumber(tol) + " (sums to " +
                            FormatNumber(total) + ")");
}

}  // namespace mnemo
