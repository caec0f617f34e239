// alg3-fusion, categorical: the corrected statement. With line 22's cost (0 on the diagonal,
// log 2 elsewhere), eq. 15 over the simplex, argmin_p OT_C(p, q) + ρ KL(p ‖ r), is solved by
//   p_i = clip(q_i, Z a r_i, Z r_i / a),  a = 2^{−1/(2ρ)},  Σ p = 1    (theory/categorical_prox.h).
// Checked against NLopt (multi-start, softmax coordinates) and by its KKT certificate, near the
// edges: ρ over six decades, p_hist with exact zeros, p_t with entries down to 1e-6. And the
// path test that refutes line 30 (CategoricalProxPathViolation) gives 0 on every path point.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <numbers>

#include "properties/generators.h"
#include "theory/categorical_prox.h"

namespace mnemo::properties {
namespace {

const bool kAlg3FusionCategoricalCrosscheckRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=3078", /*overwrite=*/0) == 0;
}();

struct CatCase {
  Eigen::VectorXd q, r;
  double rho = 1.0;
};

Eigen::VectorXd Simplex(int n, bool allow_zeros, double floor) {
  Eigen::VectorXd p(n);
  for (int i = 0; i < n; ++i) {
    p(i) = *DoubleInRange(0, 1);
    if (allow_zeros && *rc::gen::element(0, 1, 2) == 0) p(i) = 0.0;
  }
  if (p.sum() == 0.0) p(0) = 1.0;
  p /= p.sum();
  if (floor > 0.0) p = (p.array() + floor) / (1.0 + n * floor);
  return p;
}

CatCase Alg3FusionCategoricalCrosscheckDrawCase() {
  CatCase c;
  const int n = *IntInRange(2, 6);
  c.q = Simplex(n, /*allow_zeros=*/true, 0.0);
  c.r = Simplex(n, /*allow_zeros=*/false, std::pow(10.0, *DoubleInRange(-6, -1)));
  c.rho = std::pow(10.0, *DoubleInRange(-3, 3));
  RC_LOG() << std::setprecision(17) << "q=" << c.q.transpose() << " r=" << c.r.transpose()
           << " rho=" << c.rho << "\n";
  return c;
}

RC_GTEST_PROP(Alg3FusionCategorical, ClipFormulaIsTheMinimiser, ()) {
  const CatCase c = Alg3FusionCategoricalCrosscheckDrawCase();
  const theory::CategoricalProxResult exact = theory::CategoricalProx(c.q, c.r, c.rho);
  const Eigen::VectorXd oracle =
      theory::NloptCategoricalProx(c.q, c.r, c.rho, std::numbers::ln2, 3, 7u);
  const double f_oracle = theory::CategoricalProxObjective(oracle, c.q, c.r, c.rho);
  RC_LOG() << std::setprecision(17) << "clip " << exact.p.transpose() << " f=" << exact.objective
           << "; oracle " << oracle.transpose() << " f=" << f_oracle << "\n";
  RC_ASSERT(std::abs(exact.p.sum() - 1.0) <= 1e-12);
  RC_ASSERT((exact.p.array() >= 0.0).all());
  RC_ASSERT(exact.objective <= f_oracle + 1e-12 * std::max(1.0, std::abs(f_oracle)));
}

RC_GTEST_PROP(Alg3FusionCategorical, ClipFormulaSatisfiesTheKktConditions, ()) {
  const CatCase c = Alg3FusionCategoricalCrosscheckDrawCase();
  const theory::CategoricalProxResult exact = theory::CategoricalProx(c.q, c.r, c.rho);
  const double half_c = 0.5 * std::numbers::ln2;
  // (c/2) g_i + ρ (log(p_i/r_i) + 1) + ν = 0 with g_i = sign(p_i − q_i), or |g_i| ≤ 1 at p_i = q_i:
  // every i gives an interval of ν, and they must intersect.
  double nu_lo = -INFINITY, nu_hi = INFINITY;
  for (Eigen::Index i = 0; i < c.q.size(); ++i) {
    RC_ASSERT(exact.p(i) > 0.0);  // r > 0 keeps p > 0 (log p → −∞ is never optimal)
    const double base = -c.rho * (std::log(exact.p(i) / c.r(i)) + 1.0);
    const double gap = exact.p(i) - c.q(i);
    const double tol = 1e-9 * std::max(exact.p(i), c.q(i));
    if (gap > tol) {
      nu_lo = std::max(nu_lo, base - half_c - 1e-9 * (std::abs(base) + 1));
      nu_hi = std::min(nu_hi, base - half_c + 1e-9 * (std::abs(base) + 1));
    } else if (gap < -tol) {
      nu_lo = std::max(nu_lo, base + half_c - 1e-9 * (std::abs(base) + 1));
      nu_hi = std::min(nu_hi, base + half_c + 1e-9 * (std::abs(base) + 1));
    } else {
      nu_lo = std::max(nu_lo, base - half_c - 1e-9 * (std::abs(base) + 1));
      nu_hi = std::min(nu_hi, base + half_c + 1e-9 * (std::abs(base) + 1));
    }
  }
  RC_LOG() << std::setprecision(17) << "nu in [" << nu_lo << ", " << nu_hi << "]\n";
  RC_ASSERT(nu_lo <= nu_hi);
}

RC_GTEST_PROP(Alg3FusionCategorical, PathPointsHaveZeroPathViolation, ()) {
  const CatCase c = Alg3FusionCategoricalCrosscheckDrawCase();
  const theory::CategoricalProxResult exact = theory::CategoricalProx(c.q, c.r, c.rho);
  const theory::PathMembership m = theory::CategoricalProxPathViolation(exact.p, c.q, c.r, 1e-7);
  RC_LOG() << std::setprecision(17) << "p=" << exact.p.transpose() << " violation=" << m.violation
           << "\n";
  RC_ASSERT(m.violation <= 1e-9);
}

RC_GTEST_PROP(Alg3FusionCategorical, EndsOfThePathAreHistoryAndCurrent, ()) {
  const CatCase c = Alg3FusionCategoricalCrosscheckDrawCase();
  // ρ → 0: a = 2^{−1/(2ρ)} → 0 and the box [Z a r, Z r/a] opens: p = q. ρ → ∞: a → 1, p = r.
  RC_ASSERT((theory::CategoricalProx(c.q, c.r, 1e-4).p - c.q).lpNorm<1>() <= 1e-12);
  RC_ASSERT((theory::CategoricalProx(c.q, c.r, 1e12).p - c.r).lpNorm<1>() <= 1e-9);
}

}  // namespace
}  // namespace mnemo::properties
