#include "core/rng.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/errors.h"

namespace mnemo {

double Rng::Normal() {
  const double u1 = Uniform01();
  const double u2 = Uniform01();
  return std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::uint64_t Rng::Below(std::uint64_t n) {
  MNEMO_CHECK(n >= 1) << "Below(0)";
  const std::uint64_t threshold = (std::uint64_t{0} - n) % n;  // 2^64 mod n
  std::uint64_t w = engine_();
  while (w < threshold) w = engine_();
  return w % n;
}

std::string Rng::Save() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

void Rng::Restore(const std::string& state, const std::string& field) {
  std::istringstream in(state);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) ThrowInvalid(field, "is not a saved mt19937_64 state");
  in >> std::ws;
  if (!in.eof()) ThrowInvalid(field, "has trailing text after the saved mt19937_64 state");
  engine_ = engine;
}

Eigen::MatrixXd SampleDiagGaussian(const Eigen::VectorXd& mean,
                                   const Eigen::VectorXd& std,
                                   Eigen::Index n,
                                   Rng& rng) {
  RequireSize(std.size(), mean.size(), "std");
  if (n < 0) ThrowInvalid("n", "must be >= 0 (got " + std::to_string(n) + ")");
  RequireFinite(mean, "mean");
  RequireAllNonNegative(std, "std");
  Eigen::MatrixXd x(n, mean.size());
  for (Eigen::Index p = 0; p < n; ++p)
    for (Eigen::Index j = 0; j < mean.size(); ++j) x(p, j) = mean(j) + std(j) * rng.Normal();
  return x;
}

}  // namespace mnemo
