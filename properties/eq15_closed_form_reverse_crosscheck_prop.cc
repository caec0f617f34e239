// eq15-closed-form, reading C: App. C's M_π with the reverse KL(π_t ‖ π') has no closed form.
// What is checked here, on random instances near the edges:
//   - the reference's bracketed root find is the global minimiser (NLopt multi-start oracle),
//     including instances with |m_h − m_a| ≫ s_a where two local minima compete;
//   - its s* is a root of the degree-8 profiled stationarity polynomial
//     P(s) = s³(2s² + λ)² g'(s) (theory/prox_oracle.h);
//   - for m_h = m_a, P = (2s² + λ)² (2s⁴ − 2s_h s³ + λs² − λs_a²) exactly (radicals suffice);
//   - the factorisation patterns mod p that the Galois argument rests on (theory/poly_mod_p.h)
//     are consistent: they sum to the degree and their linear factors are the roots mod p.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <numeric>
#include <vector>

#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "theory/poly_mod_p.h"
#include "theory/prox_oracle.h"

namespace mnemo::properties {
namespace {

using theory::ProxCoordinate;

const bool kEq15ClosedFormReverseCrosscheckRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1517", /*overwrite=*/0) == 0;
}();

rc::Gen<ProxCoordinate> ReverseCoordinate() {
  return rc::gen::exec([] {
    ProxCoordinate c{};
    c.s_a = std::pow(10.0, *DoubleInRange(-2, 1));
    c.s_h = std::pow(10.0, *DoubleInRange(-2, 1));
    c.rho = std::pow(10.0, *DoubleInRange(-2, 2));
    c.m_a = *DoubleInRange(-3, 3);
    // Half the time a gap of up to 100 s_a + 10: the regime of two competing local minima.
    const double gap = *rc::gen::element(0, 1) ? *DoubleInRange(-3, 3)
                                               : *DoubleInRange(-1, 1) * (100.0 * c.s_a + 10.0);
    c.m_h = c.m_a + gap;
    return c;
  });
}

std::pair<double, double> ReferenceReverse(const ProxCoordinate& c) {
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, c.m_h), Eigen::VectorXd::Constant(1, c.s_h)};
  const DiagGaussian anchor{Eigen::VectorXd::Constant(1, c.m_a),
                            Eigen::VectorXd::Constant(1, c.s_a)};
  const GaussianProxResult r = GaussianProx(hist, anchor, c.rho, ProxKL::kReverse);
  return {r.minimiser.mean(0), r.minimiser.std(0)};
}

void Eq15ClosedFormReverseCrosscheckLog(const ProxCoordinate& c) {
  RC_LOG() << std::setprecision(17) << "m_h=" << c.m_h << " s_h=" << c.s_h << " m_a=" << c.m_a
           << " s_a=" << c.s_a << " lambda=" << c.rho << "\n";
}

RC_GTEST_PROP(Eq15ClosedFormReverse, RootFindIsTheGlobalMinimiser, ()) {
  const ProxCoordinate c = *ReverseCoordinate();
  Eq15ClosedFormReverseCrosscheckLog(c);
  const auto [m, s] = ReferenceReverse(c);
  const long double f_ref = theory::ProxCoordinateObjective(c, m, s, ProxKL::kReverse);
  const theory::ProxOracleResult o = theory::NloptProxCoordinate(c, ProxKL::kReverse, 16);
  RC_LOG() << std::setprecision(17) << "reference (" << m << ", " << s << ") f=" << f_ref
           << "; oracle (" << o.m << ", " << o.s << ") f=" << o.objective << "\n";
  RC_ASSERT(f_ref <= o.objective * (1.0L + 1e-12L) + 1e-300L);
}

RC_GTEST_PROP(Eq15ClosedFormReverse, MinimiserIsARootOfTheDegreeEightPolynomial, ()) {
  const ProxCoordinate c = *ReverseCoordinate();
  Eq15ClosedFormReverseCrosscheckLog(c);
  const auto [m, s] = ReferenceReverse(c);
  const std::vector<long double> p =
      theory::ReverseStationarityPolynomial<long double>(c.m_h - c.m_a, c.s_h, c.s_a, c.rho);
  RC_ASSERT(p.size() == 9u);
  long double value = 0.0L, scale = 0.0L, power = 1.0L;
  for (long double coefficient : p) {
    value += coefficient * power;
    scale += std::fabs(coefficient) * power;
    power *= s;
  }
  RC_LOG() << std::setprecision(17) << "s*=" << s << " P(s*)=" << value << " scale=" << scale
           << "\n";
  RC_ASSERT(std::fabs(value) <= 1e-13L * scale);
  // and m* is the profile mean (2s² m_h + λ m_a)/(2s² + λ).
  const double profile = (2.0 * s * s * c.m_h + c.rho * c.m_a) / (2.0 * s * s + c.rho);
  RC_ASSERT(std::abs(m - profile) <= 1e-12 * (std::abs(c.m_h) + std::abs(c.m_a) + s));
}

RC_GTEST_PROP(Eq15ClosedFormReverse, EqualMeansReduceThePolynomialToAQuartic, ()) {
  const std::int64_t s_h = *IntInRange(1, 50), s_a = *IntInRange(1, 50),
                     lambda = *IntInRange(1, 50);
  RC_LOG() << "s_h=" << s_h << " s_a=" << s_a << " lambda=" << lambda << "\n";
  const std::vector<std::int64_t> p =
      theory::ReverseStationarityPolynomial<std::int64_t>(0, s_h, s_a, lambda);
  // (2s² + λ)² (2s⁴ − 2 s_h s³ + λ s² − λ s_a²), expanded by hand below, coefficient by
  // coefficient.
  const std::vector<std::int64_t> q2 = {lambda * lambda, 0, 4 * lambda, 0, 4};
  const std::vector<std::int64_t> quartic = {-lambda * s_a * s_a, 0, lambda, -2 * s_h, 2};
  std::vector<std::int64_t> product(9, 0);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) product[i + j] += q2[i] * quartic[j];
  RC_ASSERT(p == product);
}

RC_GTEST_PROP(Eq15ClosedFormReverse, FactorPatternsCountTheRootsModP, ()) {
  const int degree = *IntInRange(2, 9);
  std::vector<std::int64_t> f(degree + 1);
  for (auto& c : f) c = *IntInRange(-50, 50);
  f.back() = *IntInRange(1, 20);
  static const std::vector<std::int64_t> primes = {3,  5,  7,  11, 13, 17, 19, 23,  29,
                                                   31, 37, 41, 43, 47, 53, 97, 101, 199};
  const std::int64_t p = *rc::gen::elementOf(primes);
  const std::vector<int> pattern = theory::FactorDegreePattern(f, p);
  RC_LOG() << "p=" << p << "\n";
  if (pattern.empty()) return;  // p | lc or f not squarefree mod p: Dedekind does not apply
  RC_ASSERT(std::accumulate(pattern.begin(), pattern.end(), 0) == degree);
  int roots = 0;  // brute force over F_p
  for (std::int64_t x = 0; x < p; ++x) {
    std::int64_t v = 0;
    for (auto it = f.rbegin(); it != f.rend(); ++it) v = ((v * x + *it) % p + p) % p;
    roots += v == 0;
  }
  RC_ASSERT(roots == static_cast<int>(std::count(pattern.begin(), pattern.end(), 1)));
}

}  // namespace
}  // namespace mnemo::properties
