// The Wasserstein–KL alignment prox of Mnemo-π over diagonal Gaussians (eq. 15; App. C's M_π):
//
//   kForward (eq. 15):  π^align = argmin_π  W_2²(π, π^hist) + ρ KL(π ‖ π_anchor)
//   kReverse (App. C):  M_π     = argmin_π  W_2²(π, ν_t)    + λ KL(π_anchor ‖ π)
//
// with π, π^hist, π_anchor diagonal Gaussians (π_anchor = π_θt, the current policy). Both
// objectives separate over coordinates; per coordinate, with π = N(m, s²), π^hist = N(m_h, s_h²),
// π_anchor = N(m_a, s_a²):
//
// Forward — closed form (the objective is strictly convex in (m, s), s > 0):
//   ∂/∂m: 2(m − m_h) + ρ (m − m_a)/s_a² = 0   ⇒  m* = (2 s_a² m_h + ρ m_a) / (2 s_a² + ρ)
//   ∂/∂s: 2(s − s_h) − ρ/s + ρ s/s_a² = 0     ⇒  (2 + ρ/s_a²) s² − 2 s_h s − ρ = 0
//                                               s* = (s_h + √(s_h² + (2 + ρ/s_a²) ρ)) / (2 +
//                                               ρ/s_a²)
//   (evaluated in an algebraically equal, cancellation-free form; see the .cc). In one dimension
//   this Gaussian is also the minimiser over all of P(ℝ): with π = T#N(0,1), T monotone, the
//   objective is convex in T and its Euler–Lagrange equation is solved by the affine T = m* + s* z.
// Reverse — no closed form: for fixed s, m*(s) = (2 s² m_h + ρ m_a) / (2 s² + ρ); the profile
//   g(s) = f(m*(s), s) = ρδ²/(2s² + ρ) + (s − s_h)² + ρ log(s/s_a) + ρ s_a²/(2s²) − ρ/2,
//   δ = m_h − m_a, with g'(s) = 2(s − s_h) + ρ/s − ρ s_a²/s³ − 4ρδ² s/(2s² + ρ)²,
//   is minimised by a search for the roots of g' with − → + sign change (the local minima of g):
//     1. brackets: g' < 0 on (0, s_lo] with s_lo = ½ min(s_a/√2, (ρ s_a²/4)^{1/4}), and g' > 0 on
//        [s_hi, ∞) with s_hi = 2 max(2 s_h, (ρ(s_a² + δ²))^{1/4}) (both proved in the .cc), so
//        every local minimum of g, the global one included, lies in (s_lo, s_hi);
//     2. a geometric grid of [s_lo, s_hi] (100 points per decade, at least 64), each − → + sign
//        change of g' between neighbours giving a bracket; where g' has a grid-local extremum of
//        one sign, a Brent search of g' over the two neighbouring cells, which adds the bracket of
//        a pair of sign changes hidden inside one cell if it finds one;
//     3. on each bracket a root of g' to a bracket of 4 ulps (Boost.Math TOMS 748, finished by
//        bisection where TOMS 748 cannot), and of all these roots the one with the least g.
//   What is guaranteed: the returned s is (to 4 ulps) a point where g' changes sign from − to +,
//   i.e. a local minimiser of g, and its g is the least among the local minima that steps 2–3
//   found. It is the global minimiser whenever every local minimum of g shows as a sign change of
//   g' between two grid points or is revealed by step 2's Brent search — in particular whenever g
//   has one local minimum (the forward-like regime: small |δ|, or ρ small or large against s_a²
//   and δ²). NOT guaranteed: a local minimum whose whole basin (the interval where g' < 0 then
//   > 0) lies inside one grid cell of ratio 10^{1/100} ≈ 1.023 and leaves no grid-local extremum
//   of g' can be missed; the result is then the best of the others. Evidence: the dense-grid check
//   (ReverseProxIsGlobalMinimiser, gaussian_prox_test.cc) and the multi-started NLopt / Ceres
//   cross-check (gaussian_prox_crosscheck_test.cc) agree on every tested instance.
//   Numbers: g' and the comparison key g are evaluated in long double (.cc), whose exponent range
//   on x86-64 holds every term, so finite inputs from 1e-300 to 1e300 are handled (e.g.
//   ρ = 1e300, or s_h = 1e160); the bracket ends and the grid are formed without overflow. Where
//   the numbers still leave the range of
//   doubles (m_h − m_a overflows, g' is NaN, the range [s_lo, s_hi] is not representable), the
//   result says so: converged = false, `message` names the coordinate and the reason, and the
//   minimiser and the terms are NaN. That is a numerical outcome, not an error. The forward
//   closed form forms its ratios σ_hist/σ_anchor and ρ/σ_anchor² in long double and cannot fail
//   on x86-64; where long double is double it fails the same way once those ratios overflow.
//   Checked over random instances with every parameter of magnitude 1e-300..1e300
//   (ProxIsNoWorseThanHistOrAnchorAcrossMagnitudes): no failure in either direction. Inputs
//   beyond that (subnormal σ, |m_h − m_a| > 1.8e308) can end in converged = false.
//   The reverse objective is NOT jointly convex: ρδ²/(2s² + ρ) is a decreasing step of height δ²,
//   and for |δ| large against s_a and √ρ the profile has two local minima, a narrow one at
//   s ≈ s_a and a wide one at s ~ max(s_h, (ρδ²/2)^{1/4}); either can be the global one, e.g.
//   (m_h, s_h, m_a, s_a, ρ) = (2, 3, 0, 0.01, 0.3): g(0.0116) ≈ 12.93, g(2.97) ≈ 1.63 (wide wins);
//   (14, 0.03, 0, 0.15, 44): g(0.151) ≈ 195.8, g(5.17) ≈ 248.7 (narrow wins). At a tie the argmin
//   is set-valued and M_π jumps (discontinuously in the anchor; see gaussian_prox_test.cc).
//
// ρ here is eq. 15's ρ and App. C's λ (proofs_notes/notation.md).
// Limits: ρ → 0 gives π^hist; ρ → ∞ gives π_anchor (both readings).
// Preconditions: valid Gaussians of one dimension, ρ finite and > 0 (InvalidArgument naming
// "hist", "anchor" or "rho" otherwise).
#pragma once

#include <string>
#include <string_view>

#include "reference/diag_gaussian.h"

namespace mnemo {

enum class ProxKL { kForward, kReverse };

struct GaussianProxResult {
  DiagGaussian minimiser;   ///< the argmin π*
  double objective = 0.0;   ///< W_2²(π*, π^hist) + ρ KL(·) at π*
  double w2_squared = 0.0;  ///< W_2²(π*, π^hist)
  double kl = 0.0;          ///< the KL term (without ρ) at π*
  int root_finds = 0;       ///< reverse: 1-D root finds run over all coordinates (0 if forward)
  bool converged = true;    ///< false if no minimiser was found on some coordinate (see above)
  std::string message;      ///< why, when converged is false ("coordinate j: ..."); else empty
};

// The objective W_2²(π, hist) + ρ KL(·) of `direction`, at any π (for tests and oracles).
double GaussianProxObjective(const DiagGaussian& pi,
                             const DiagGaussian& hist,
                             const DiagGaussian& anchor,
                             double rho,
                             ProxKL direction);

// Default direction kForward: from the paper's main text (eq. 15); kReverse is App. C's M_π. ρ has
// no default: the paper gives no value (eq. 15 "ρ", App. C "λ > 0").
GaussianProxResult GaussianProx(const DiagGaussian& hist,
                                const DiagGaussian& anchor,
                                double rho,
                                ProxKL direction = ProxKL::kForward);

const char* ToString(ProxKL direction);
// "forward" or "reverse".
ProxKL ParseProxKL(std::string_view name, std::string_view field = "kl");

}  // namespace mnemo
