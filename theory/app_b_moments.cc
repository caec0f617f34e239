#include "theory/app_b_moments.h"

#include <cmath>
#include <cstdint>

#include "core/errors.h"

namespace mnemo::theory::app_b {

Rational Exact(double x) {
  RequireFinite(x, "x");
  // x = mantissa · 2^exponent with an integer mantissa of at most 53 bits.
  int exponent = 0;
  const double fraction = std::frexp(x, &exponent);  // x = fraction · 2^exponent, |fraction| < 1
  const auto mantissa = static_cast<std::int64_t>(std::ldexp(fraction, 53));  // exact
  exponent -= 53;
  Rational q(mantissa);
  if (exponent > 0) {
    q *= boost::multiprecision::pow(boost::multiprecision::cpp_int(2), exponent);
  } else if (exponent < 0) {
    q /= boost::multiprecision::pow(boost::multiprecision::cpp_int(2), -exponent);
  }
  return q;
}

double ToDouble(const Rational& q) {
  return q.convert_to<double>();
}

double DyadicUniform(Rng& rng, double lo, double hi, int bits) {
  MNEMO_CHECK(bits >= 1 && bits <= 20) << "bits = " << bits;
  MNEMO_CHECK(lo <= hi) << "lo = " << lo << ", hi = " << hi;
  const std::int64_t steps = std::int64_t(1) << bits;
  auto k = static_cast<std::int64_t>(rng.Uniform01() * static_cast<double>(steps + 1));
  if (k > steps) k = steps;
  // (hi − lo)·k and the division by 2^bits are exact for dyadic lo, hi with few bits.
  return lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(steps);
}

int UniformInt(Rng& rng, int lo, int hi) {
  MNEMO_CHECK(lo <= hi) << "lo = " << lo << ", hi = " << hi;
  const auto span = static_cast<std::int64_t>(hi) - lo + 1;
  auto k = static_cast<std::int64_t>(rng.Uniform01() * static_cast<double>(span));
  if (k >= span) k = span - 1;
  return static_cast<int>(lo + k);
}

bool Bernoulli(Rng& rng, double p) {
  return rng.Uniform01() < p;
}

RationalDirection UnitCircleRational(const Rational& t) {
  const Rational t2 = t * t;
  const Rational denom = 1 + t2;
  return {(1 - t2) / denom, 2 * t / denom};  // ((1 − t²), 2t)/(1 + t²): cos² + sin² = 1 exactly
}

Verdict CombineReadings(const std::vector<Verdict>& as_written, bool corrected_holds) {
  int holds = 0;
  int refuted = 0;
  for (Verdict v : as_written) {
    if (v == Verdict::kHolds) ++holds;
    if (v == Verdict::kRefuted) ++refuted;
  }
  if (refuted == 0 && holds == static_cast<int>(as_written.size())) return Verdict::kHolds;
  if (holds > 0 && corrected_holds) return Verdict::kHoldsWithCorrection;
  return Verdict::kRefuted;
}

}  // namespace mnemo::theory::app_b
