// RapidCheck generators shared by the properties of Appendix B (B.1, B.2, B.3): the fusion weight
// β, the √κ of the (A2) bounds and the rational correlations, all on dyadic grids so that every
// drawn double is exact in the rational arithmetic of theory/app_b_moments.h.
#pragma once

#include <rapidcheck.h>

#include <cstdint>

#include "properties/generators.h"
#include "theory/app_b_moments.h"

namespace mnemo::properties {

inline constexpr std::int64_t kDyadicSteps = std::int64_t(1) << 20;  // dyadic grid: exact doubles

// β ∈ [0, 1], with mass at and near the ends.
inline rc::Gen<double> BetaGen() {
  return rc::gen::oneOf(
      rc::gen::just(0.0), rc::gen::just(1.0), DoubleInRange(0.0, 1.0 / 1024, kDyadicSteps),
      DoubleInRange(1.0 - 1.0 / 1024, 1.0, kDyadicSteps), DoubleInRange(0.0, 1.0, kDyadicSteps));
}

// √κ ∈ [0, 1 − 2^-20], with mass at 0 and just below 1.
inline rc::Gen<double> SqrtKappaGen() {
  return rc::gen::oneOf(rc::gen::just(0.0), rc::gen::just(1.0 - 1.0 / (1 << 20)),
                        DoubleInRange(1.0 - 1.0 / 1024, 1.0 - 1.0 / (1 << 20), 1 << 10),
                        DoubleInRange(0.0, 1.0 - 1.0 / (1 << 20), 1 << 10));
}

// t of the rational correlation ρ = ±(1 − t²)/(1 + t²): t = 0 gives ρ = ±1.
inline rc::Gen<double> CorrelationParamGen() {
  return rc::gen::oneOf(rc::gen::just(0.0), rc::gen::just(1.0),
                        DoubleInRange(0.0, 1.0 / 1024, kDyadicSteps),
                        DoubleInRange(0.0, 1.0, kDyadicSteps));
}

// ρ and √(1 − ρ²), both rational: with ρ = ±(1 − t²)/(1 + t²), √(1 − ρ²) = 2t/(1 + t²).
struct Correlation {
  theory::app_b::Rational rho, rho_perp;
};

inline Correlation MakeCorrelation(double t, bool negative) {
  using theory::app_b::Rational;
  const Rational tt = theory::app_b::Exact(t), den = 1 + tt * tt;
  const Rational rho = (1 - tt * tt) / den;
  return {negative ? Rational(-rho) : rho, 2 * tt / den};
}

}  // namespace mnemo::properties
