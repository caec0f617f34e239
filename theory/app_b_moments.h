// Exact second-moment algebra of App. B (Lemmas B.1, B.2, Theorem B.3), shared by the checkers
// theory/claim_b1.cc, claim_b2.cc, claim_b3.cc and their tests.
//
// Lemmas B.1 and B.2 are polynomial identities and inequalities in β, √κ, ρ and the second
// moments of the noises ξ = ĝ − g and ζ = ḡ − E ḡ. Parametrised by standard deviations (√κ,
// std ξ, std ζ) rather than variances, every quantity stays rational; drawn on a dyadic grid with
// few significant bits, every parameter is an exact double whose square is exact too. The two
// sides of each statement are then evaluated EXACTLY in rational arithmetic (cpp_rational): a
// verdict never rests on round-off, and a witness's numbers (dyadic, so printed exactly by JSON's
// 17 digits) reproduce it exactly.
//
// Names (proofs_notes/notation.md): beta_mix = β, sqrt_kappa = √κ (κ = kappa_var), rho_corr = ρ_t,
// sigma2_noise = σ², var_xi = Var ξ, var_zeta = Var ζ, cov_xi_zeta = Cov(ξ, ζ).
#pragma once

#include <boost/multiprecision/cpp_int.hpp>
#include <type_traits>
#include <vector>

#include "core/rng.h"
#include "theory/claim.h"

namespace mnemo::theory::app_b {

using Rational = boost::multiprecision::cpp_rational;

// The exact value of a finite double (a dyadic rational). Throws InvalidArgument on NaN or ±inf.
Rational Exact(double x);
// The double nearest to q (for reporting; round-to-nearest of the exact quotient).
double ToDouble(const Rational& q);

// Uniform on the grid lo + (hi − lo) k / 2^bits, k ∈ {0, …, 2^bits}. lo and hi must be dyadic with
// few significant bits (1/8, 3/4, 2, …) and bits ≤ 20, so that each grid point has at most 26
// significant bits: the point and its square are exact doubles.
double DyadicUniform(Rng& rng, double lo, double hi, int bits = 20);
// A uniform integer in [lo, hi].
int UniformInt(Rng& rng, int lo, int hi);
// True with probability p.
bool Bernoulli(Rng& rng, double p);

// χ(β, κ, ρ) = (1 − β)² + β²κ + 2β(1 − β)ρ√κ  (Lemma B.1's factor, Lemma B.2's χ_t), written in
// r = √κ so that it is a polynomial.
// (T is deduced from the first argument only, so that cpp_rational expressions convert.)
template <class T>
T Chi(const T& beta_mix,
      const std::type_identity_t<T>& sqrt_kappa,
      const std::type_identity_t<T>& rho_corr) {
  const T one_minus = T(1) - beta_mix;  // 1 − β
  return T(one_minus * one_minus + beta_mix * beta_mix * sqrt_kappa * sqrt_kappa +
           T(2) * beta_mix * one_minus * rho_corr * sqrt_kappa);
}

// χ⁺ = χ(β, κ, max(ρ, 0)) = (1 − β)² + β²κ + 2β(1 − β)ρ⁺√κ: the factor that (A2)'s variance
// BOUNDS support (proofs_notes/B.2.md). χ⁺ = χ for ρ ≥ 0, and χ⁺ ≤ (1 − β + β√κ)² ≤ 1.
template <class T>
T ChiPlus(const T& beta_mix,
          const std::type_identity_t<T>& sqrt_kappa,
          const std::type_identity_t<T>& rho_corr) {
  return Chi<T>(beta_mix, sqrt_kappa, rho_corr > T(0) ? T(rho_corr) : T(0));
}

// Var((1 − β)ξ + βζ) = (1 − β)² Var ξ + β² Var ζ + 2β(1 − β) Cov(ξ, ζ) (bilinearity of the
// covariance; for vectors read Var as E‖·‖² of the centred vector and Cov as E⟨ξ, ζ⟩).
template <class T>
T FusedNoiseVariance(const T& beta_mix,
                     const std::type_identity_t<T>& var_xi,
                     const std::type_identity_t<T>& var_zeta,
                     const std::type_identity_t<T>& cov_xi_zeta) {
  const T one_minus = T(1) - beta_mix;
  return T(one_minus * one_minus * var_xi + beta_mix * beta_mix * var_zeta +
           T(2) * beta_mix * one_minus * cov_xi_zeta);
}

// A point on the unit circle with rational coordinates, from t ∈ [0, 1]:
// (cos φ, sin φ) = ((1 − t²)/(1 + t²), 2t/(1 + t²)), φ = 2 arctan t ∈ [0, π/2].
struct RationalDirection {
  Rational cos_phi;
  Rational sin_phi;
};
RationalDirection UnitCircleRational(const Rational& t);

// The claim's verdict from its readings. `as_written` are the readings of the statement as the
// paper writes it; `corrected_holds` says whether the corrected statement was checked and held.
//   every as-written reading holds                       → holds;
//   some hold, some refuted, and the correction holds     → holds-with-correction;
//   otherwise (all refuted, or the correction fails)       → refuted.
Verdict CombineReadings(const std::vector<Verdict>& as_written, bool corrected_holds);

}  // namespace mnemo::theory::app_b
