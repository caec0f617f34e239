#include "reference/gaussian_prox.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_w2.h"

namespace mnemo {
namespace {

// One coordinate of the prox: π = N(m, s²), π^hist = N(m_h, s_h²), π_anchor = N(m_a, s_a²).
struct Coordinate {
  double m_h, s_h, m_a, s_a, rho;
};

// Grid density of the search for sign changes of g' (points per factor 10 in s): neighbours differ
// by the factor 10^(1/100) ≈ 1.023.
constexpr double kGridPointsPerDecade = 100.0;
constexpr int kMinGridPoints = 64;
// TOMS 748 budget per root; a bracketed root of a smooth function needs ~10–20 evaluations. When
// it runs out (toms748_solve returns silently), bisection finishes the bracket.
constexpr std::uintmax_t kRootIterationBudget = 200;

// The convex combination w_h m_h + w_a m_a with w_a = 1/(1 + t), w_h = 1/(1 + 1/t), t ≥ 0 (t = 0
// and t = ∞ give m_a and m_h). Written with both weights, not as m_h + w_a (m_a − m_h), so that an
// m* next to m_a (w_a ≈ 1) is accurate relative to m_a rather than to m_h.
double ConvexCombination(double m_h, double m_a, double t) {
  return m_h / (1.0 + 1.0 / t) + m_a / (1.0 + t);
}

// m*(s) = (2 s² m_h + ρ m_a)/(2 s² + ρ): ∂f/∂m = 0 at fixed s; t = 2s²/ρ.
double ReverseProfileMean(const Coordinate& c, double s) {
  const double v = s / std::sqrt(c.rho);  // v = s/√ρ
  return ConvexCombination(c.m_h, c.m_a, 2.0 * v * v);
}

// g'(s) = ∂f/∂s (m*(s), s) (envelope theorem)
//       = 2(s − s_h) + ρ/s − ρ s_a²/s³ − 4ρ δ² s/(2s² + ρ)²,  δ = m_h − m_a,
// evaluated in long double: on x86-64 its 15-bit exponent holds every term for all finite inputs
// (ρ s_a²/s³ reaches 1e1200 for s_a = 1e300, s = 1e-300; ρ/s drops to 1e-600 for ρ = 1e-300,
// s = 1e300), where doubles overflow to ±inf (wrong sign of the sum) or underflow to 0. Only the
// sign of g' and its roots are used, so the result is rounded to double keeping its sign: a value
// below the smallest subnormal is returned as ±denorm_min, never as a zero of the wrong kind.
// (Where long double is double, e.g. MSVC or AArch64 macOS, the range is that of doubles, and
// inputs beyond it end in converged = false.)
double ReverseProfileSlope(const Coordinate& c, double s) {
  using Wide = long double;
  const Wide x = s;
  const Wide delta = Wide(c.m_h) - c.m_a;                           // δ = m_h − m_a
  const Wide ratio = c.s_a / x;                                     // s_a / s
  const Wide shrink = delta / (2.0L * x * x + c.rho);               // δ / (2s² + ρ)
  const Wide value = 2.0L * (x - c.s_h)                             // ∂W_2²/∂s
                     + c.rho * (1.0L - ratio) * (1.0L + ratio) / x  // ρ (1/s − s_a²/s³): ∂KL/∂s
                     - 4.0L * c.rho * x * shrink * shrink;  // ρ ∂/∂s of (m* − m_a)²/(2s²)
  const double rounded = static_cast<double>(value);
  if (rounded == 0.0 && value != 0.0)
    return value > 0 ? std::numeric_limits<double>::denorm_min()
                     : -std::numeric_limits<double>::denorm_min();
  return rounded;
}

// Forward (eq. 15), closed form; the objective is strictly convex in (m, s).
std::pair<double, double> ForwardCoordinate(const Coordinate& c) {
  // m* = (2 s_a² m_h + ρ m_a)/(2 s_a² + ρ), the convex combination with t = 2 s_a²/ρ = 2q².
  const double q = c.s_a / std::sqrt(c.rho);  // q = s_a/√ρ
  const double m = ConvexCombination(c.m_h, c.m_a, 2.0 * q * q);
  // s ∂f/∂s = 0 is k s² − 2 s_h s − ρ = 0 with k = 2 + ρ/s_a², whose positive root is
  //   s* = (s_h + √(s_h² + kρ))/k.
  // In x = s/s_a, α = s_h/s_a, β = ρ/s_a² it reads (2 + β)x² − 2αx − β = 0, and with
  // D = α² + 2β + β² (so √D − α = β(2 + β)/(√D + α)) the root is x* = 1 + (α − 1) F, where
  //   F = [1 + (α + 1)/(√D + 1 + β)] / (2 + β),
  //   1 − F = β [(1 + β)(2 + β)/(√D + α) + α + 2 + β] / ((√D + 1 + β)(2 + β)),
  // both sums of positive terms. So s* = s_a + (s_h − s_a) F = s_h + (s_a − s_h)(1 − F); the form
  // with the smaller weight is used, which keeps s* accurate relative to its distance from the
  // nearer of s_a (large ρ) and s_h (small ρ), not only relative to s*.
  // α, β and the weights are formed in long double: α = s_h/s_a and β = ρ/s_a² leave the double
  // range for inputs within it (s_h = 1e40, s_a = 1e-288: α = 1e328), where doubles give inf/inf.
  using Wide = long double;
  const Wide alpha = Wide(c.s_h) / c.s_a;                                           // α = s_h/s_a
  const Wide beta = Wide(c.rho) / (Wide(c.s_a) * c.s_a);                            // β = ρ/s_a²
  const Wide sqrt_d = std::hypot(alpha, std::sqrt(beta) * std::sqrt(2.0L + beta));  // √D
  const Wide f_weight = (1.0L + (alpha + 1.0L) / (sqrt_d + 1.0L + beta)) / (2.0L + beta);  // F
  double s;
  if (f_weight <= 0.5L) {
    s = static_cast<double>(c.s_a + (Wide(c.s_h) - c.s_a) * f_weight);  // s* = s_a + (s_h − s_a) F
  } else {
    const Wide g_weight = beta *
                          ((1.0L + beta) * (2.0L + beta) / (sqrt_d + alpha) + alpha + 2.0L + beta) /
                          ((sqrt_d + 1.0L + beta) * (2.0L + beta));  // 1 − F
    s = static_cast<double>(c.s_h +
                            (Wide(c.s_a) - c.s_h) * g_weight);  // s* = s_h + (s_a − s_h)(1 − F)
  }
  return {m, s};
}

// The outcome of one reverse coordinate: the minimiser, or why the search failed.
struct ReverseOutcome {
  double m = std::numeric_limits<double>::quiet_NaN();
  double s = std::numeric_limits<double>::quiet_NaN();
  std::string failure;  ///< empty on success
};

// The comparison key of candidate roots: g(s) = f(m*(s), s) = (m − m_h)² + (s − s_h)² +
// ρ [φ(s_a/s) + ½ ((m_a − m)/s)²], φ(r) = (r² − 1)/2 − log r (the two parts of KL(anchor ‖ π),
// gaussian_kl.h), summed in long double. Only the order of the candidates matters, and on x86-64
// the 15-bit exponent of long double keeps every term finite for all finite inputs, where the
// double sum overflows (s_h = 1e160 puts (s − s_h)² near 1e320 one cell away; m_h − m_a = 2e300
// with s = 1e-300 puts ((m_a − m)/s)² near 1e1200). φ near r = 1 comes from the cancellation-free
// double form of GaussianKLCoordinate (with equal means it is φ alone).
long double ReverseObjectiveKey(const Coordinate& c, double m, double s) {
  using Wide = long double;
  const Wide dm = Wide(m) - c.m_h, ds = Wide(s) - c.s_h;
  const Wide z = (Wide(c.m_a) - m) / s;  // (m_a − m)/s
  const double u = (c.s_a - s) / s;      // r − 1, r = s_a/s
  Wide phi;
  if (std::abs(u) < 0.5) {
    phi = internal::GaussianKLCoordinate(0.0, c.s_a, 0.0, s);  // φ(r), accurate near r = 1
  } else {
    const Wide r = Wide(c.s_a) / s;
    phi = 0.5L * (r * r - 1.0L) - std::log(r);
  }
  return dm * dm + ds * ds + Wide(c.rho) * (phi + 0.5L * z * z);
}

// s_lo (s_hi/s_lo)^t, also when s_hi/s_lo overflows (s_lo ≈ 1e-300, s_hi ≈ 1e300).
double GridPoint(double s_lo, double s_hi, double t) {
  const double ratio = s_hi / s_lo;
  if (std::isfinite(ratio)) return s_lo * std::pow(ratio, t);
  const double log_lo = std::log2(s_lo);
  return std::exp2(log_lo + (std::log2(s_hi) - log_lo) * t);
}

// Bisection of g' on [a, b] with g'(a) < 0 ≤ g'(b) until a and b are adjacent doubles. It finishes
// every bracket: after TOMS 748 (whose 4-ulp bracket it splits in two or three steps, so that a
// g' that is a step function at the scale of an ulp — s_h = 1e160, where 2(s − s_h) jumps by
// 2 ulp(s_h) ≈ 3e144 — still has its sign change located exactly), and alone where TOMS 748 cannot
// be used or goes astray. Every step halves the bracket, so ~2100 steps reach adjacent doubles
// from any bracket; false if g' is NaN on the way.
template <typename Slope>
bool Bisect(const Slope& slope, double& a, double& b) {
  for (int step = 0; step < 4096; ++step) {
    const double mid = a + 0.5 * (b - a);
    if (mid <= a || mid >= b) return true;  // adjacent doubles
    const double value = slope(mid);
    if (std::isnan(value)) return false;
    (value < 0.0 ? a : b) = mid;
  }
  return false;
}

// Reverse (App. C's M_π): the least of the local minima of the profile g(s) = f(m*(s), s) on s > 0
// that the search below finds (see the header for exactly what is guaranteed).
ReverseOutcome ReverseCoordinate(const Coordinate& c, int* root_finds) {
  namespace bt = boost::math::tools;
  ReverseOutcome out;
  const auto fail = [&](std::string why) {
    out.m = out.s = std::numeric_limits<double>::quiet_NaN();
    out.failure = std::move(why);
    return out;
  };
  const double delta = c.m_h - c.m_a;
  if (!std::isfinite(delta))
    return fail(
        fmt::format("m_h − m_a = {} − {} overflows", FormatNumber(c.m_h), FormatNumber(c.m_a)));
  const auto slope = [&c](double s) { return ReverseProfileSlope(c, s); };
  // Lower bracket. Dropping −2s_h and the δ term, s³ g'(s) ≤ 2s⁴ + ρs² − ρ s_a², which is < 0
  // whenever s < s_1 := min(s_a/√2, (ρ s_a²/4)^{1/4}); s_lo = s_1/2 (margin against rounding).
  // g' < 0 on all of (0, s_lo], so g decreases there. (√s_a · ρ^{1/4}/√2 = (ρ s_a²/4)^{1/4},
  // written so that nothing overflows.)
  const double s_1 = std::min(c.s_a / std::sqrt(2.0),
                              std::sqrt(c.s_a) * std::sqrt(std::sqrt(c.rho)) / std::sqrt(2.0));
  const double s_lo = 0.5 * s_1;
  // Upper bracket. Dropping ρ/s and using (2s² + ρ)² ≥ 4s⁴, g'(s) ≥ 2(s − s_h) − K/s³ with
  // K = ρ(s_a² + δ²); for s ≥ 2 s_h this is ≥ s − K/s³ > 0 once s⁴ > K. s_hi = 2 max(2 s_h,
  // K^{1/4}) (margin); g' > 0 on all of [s_hi, ∞), so g increases there.
  const double k_quarter = std::sqrt(std::sqrt(c.rho)) * std::sqrt(std::hypot(c.s_a, delta));
  const double s_hi = 2.0 * std::max(2.0 * c.s_h, k_quarter);
  if (!(s_lo > 0.0) || !std::isfinite(s_hi) || !(s_lo < s_hi))
    return fail(fmt::format("the search range [{}, {}] of s is not representable",
                            FormatNumber(s_lo), FormatNumber(s_hi)));
  const double slope_lo = slope(s_lo);
  const double slope_hi = slope(s_hi);
  if (!(slope_lo < 0.0 && slope_hi > 0.0))
    return fail(fmt::format(
        "g' has no usable sign at the ends of [{}, {}] (g' = {}, {}): the "
        "numbers are out of the range of doubles",
        FormatNumber(s_lo), FormatNumber(s_hi), FormatNumber(slope_lo), FormatNumber(slope_hi)));
  // Geometric grid s_k = s_lo (s_hi/s_lo)^{k/(n−1)} and g'(s_k).
  const double decades = std::log10(s_hi) - std::log10(s_lo);
  const int n =
      std::max(kMinGridPoints, static_cast<int>(std::ceil(kGridPointsPerDecade * decades)));
  std::vector<double> grid(n), slopes(n);
  for (int k = 0; k < n; ++k) {
    grid[k] = k == 0 ? s_lo : k == n - 1 ? s_hi : GridPoint(s_lo, s_hi, double(k) / (n - 1));
    slopes[k] = k == 0 ? slope_lo : k == n - 1 ? slope_hi : slope(grid[k]);
    if (std::isnan(slopes[k]))
      return fail(
          fmt::format("g'({}) is not a number (the terms overflow)", FormatNumber(grid[k])));
  }

  // Brackets [a, b] with g'(a) < 0 ≤ g'(b): each holds a local minimum of g.
  std::vector<std::pair<double, double>> brackets;
  for (int k = 0; k + 1 < n; ++k)
    if (slopes[k] < 0.0 && slopes[k + 1] >= 0.0) brackets.emplace_back(grid[k], grid[k + 1]);
  // A pair of sign changes inside one grid cell is invisible above. Where g' has a grid-local
  // extremum of one sign (a local min of g' > 0, or a local max of g' < 0), locate the extremum
  // of g' on the two neighbouring cells (Brent) and, if g' changes sign there, add the bracket of
  // the local minimum of g it reveals.
  for (int k = 1; k + 1 < n; ++k) {
    const bool positive_dip = slopes[k - 1] > 0.0 && slopes[k] > 0.0 && slopes[k + 1] > 0.0 &&
                              slopes[k] < slopes[k - 1] && slopes[k] <= slopes[k + 1];
    const bool negative_bump = slopes[k - 1] < 0.0 && slopes[k] < 0.0 && slopes[k + 1] < 0.0 &&
                               slopes[k] > slopes[k - 1] && slopes[k] >= slopes[k + 1];
    if (!positive_dip && !negative_bump) continue;
    if (!std::isfinite(slopes[k - 1]) || !std::isfinite(slopes[k + 1])) continue;
    const double sign = positive_dip ? 1.0 : -1.0;
    std::uintmax_t iters = kRootIterationBudget;
    const auto [s_ext, value] =
        bt::brent_find_minima([&](double s) { return sign * slope(s); }, grid[k - 1], grid[k + 1],
                              std::numeric_limits<double>::digits / 2, iters);
    // sign · g' stays > 0 (or is not a number): no hidden stationary point found
    if (!(value < 0.0) || !(sign * slope(s_ext) < 0.0)) continue;
    // positive_dip: g' < 0 at s_ext, > 0 at s_{k+1}; negative_bump: g' < 0 at s_{k−1}, > 0 at
    // s_ext.
    brackets.emplace_back(positive_dip ? std::pair{s_ext, grid[k + 1]}
                                       : std::pair{grid[k - 1], s_ext});
  }
  // g'(s_lo) < 0 < g'(s_hi) and no NaN on the grid imply a sign change between neighbours.
  if (brackets.empty()) return fail("no sign change of g' found on the grid");

  // TOMS 748 on each bracket, run down to a bracket of a few ulps (eps_tolerance stops at 4ε, which
  // for s ≫ 1 leaves (s − s_h)² visibly above its attainable minimum), then bisection down to two
  // adjacent doubles (see Bisect). Of the final bracket's two ends, keep the one with the least
  // f(m*(s), s); over all brackets, the least such root.
  const auto tight = [](double a, double b) {
    return std::abs(b - a) <= 4.0 * std::numeric_limits<double>::epsilon() * std::min(a, b);
  };
  double best_m = 0.0, best_s = 0.0;
  long double best_f = std::numeric_limits<long double>::infinity();
  for (auto [lo, hi] : brackets) {
    ++*root_finds;
    const double f_lo = slope(lo), f_hi = slope(hi);
    if (std::isfinite(f_lo) && std::isfinite(f_hi) && f_lo < 0.0 && f_hi > 0.0) {
      std::uintmax_t iters = kRootIterationBudget;
      const auto [a, b] = bt::toms748_solve(slope, lo, hi, f_lo, f_hi, tight, iters);
      // Keep TOMS 748's bracket only if it is one (a g' that is flat at the scale of its values can
      // lead its interpolation astray); otherwise bisect the whole bracket.
      if (lo <= a && a <= b && b <= hi && slope(a) < 0.0 && slope(b) >= 0.0) {
        lo = a;
        hi = b;
      }
    }
    if (!Bisect(slope, lo, hi))
      return fail(fmt::format("the root find of g' on [{}, {}] did not converge", FormatNumber(lo),
                              FormatNumber(hi)));
    for (const double s : {lo, hi}) {                      // candidates s_r for the root of g'
      const double m = ReverseProfileMean(c, s);           // m*(s_r)
      const long double f = ReverseObjectiveKey(c, m, s);  // g(s_r) = f(m*(s_r), s_r)
      if (f < best_f) {
        best_m = m;
        best_s = s;
        best_f = f;
      }
    }
  }
  if (!(best_f < std::numeric_limits<long double>::infinity()))
    return fail("the objective is not finite at any root of g'");
  out.m = best_m;
  out.s = best_s;
  return out;
}

void ValidateProxInputs(const DiagGaussian& hist, const DiagGaussian& anchor, double rho) {
  RequireSameDim(hist, anchor, "hist", "anchor");
  RequirePositive(rho, "rho");
}

}  // namespace

double GaussianProxObjective(const DiagGaussian& pi,
                             const DiagGaussian& hist,
                             const DiagGaussian& anchor,
                             double rho,
                             ProxKL direction) {
  ValidateProxInputs(hist, anchor, rho);
  RequireSameDim(hist, pi, "hist", "pi");
  // W_2²(π, π^hist) (gaussian_w2.h).
  const double w2 = GaussianW2Squared(pi, hist);
  // KL(π ‖ π_anchor) (eq. 15) or KL(π_anchor ‖ π) (App. C).
  const double kl = direction == ProxKL::kForward ? GaussianKL(pi, anchor) : GaussianKL(anchor, pi);
  return w2 + rho * kl;  // W_2² + ρ KL
}

GaussianProxResult GaussianProx(const DiagGaussian& hist,
                                const DiagGaussian& anchor,
                                double rho,
                                ProxKL direction) {
  ValidateProxInputs(hist, anchor, rho);
  const Eigen::Index d = hist.dim();
  GaussianProxResult result;
  result.minimiser = DiagGaussian{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  // Both objectives are sums over coordinates j of terms in (m_j, s_j) alone.
  for (Eigen::Index j = 0; j < d; ++j) {
    const Coordinate c{hist.mean(j), hist.std(j), anchor.mean(j), anchor.std(j), rho};
    double m, s;
    if (direction == ProxKL::kForward) {
      std::tie(m, s) = ForwardCoordinate(c);
    } else {
      ReverseOutcome outcome = ReverseCoordinate(c, &result.root_finds);
      if (!outcome.failure.empty() && result.converged) {
        result.converged = false;
        result.message = fmt::format("coordinate {}: {}", j, outcome.failure);
      }
      m = outcome.m;
      s = outcome.s;
    }
    if (result.converged && !(std::isfinite(m) && std::isfinite(s) && s > 0.0)) {
      result.converged = false;
      result.message = fmt::format(
          "coordinate {}: the minimiser (m, s) = ({}, {}) is not a valid "
          "Gaussian (the numbers are out of the range of doubles)",
          j, FormatNumber(m), FormatNumber(s));
    }
    result.minimiser.mean(j) = m;
    result.minimiser.std(j) = s;
  }
  if (!result.converged) {
    // No silently invalid result: the minimiser and the terms are NaN, `message` says why.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    result.minimiser.mean.setConstant(nan);
    result.minimiser.std.setConstant(nan);
    result.objective = result.w2_squared = result.kl = nan;
    return result;
  }
  // The terms at π*, from the closed forms of gaussian_w2.h and gaussian_kl.h.
  result.w2_squared = GaussianW2Squared(result.minimiser, hist);
  result.kl = direction == ProxKL::kForward ? GaussianKL(result.minimiser, anchor)
                                            : GaussianKL(anchor, result.minimiser);
  result.objective = result.w2_squared + rho * result.kl;  // W_2²(π*, π^hist) + ρ KL(·)
  return result;
}

const char* ToString(ProxKL direction) {
  switch (direction) {
    case ProxKL::kForward:
      return "forward";
    case ProxKL::kReverse:
      return "reverse";
  }
  MNEMO_CHECK(false) << "unknown ProxKL " << static_cast<int>(direction);
}

ProxKL ParseProxKL(std::string_view name, std::string_view field) {
  if (name == "forward") return ProxKL::kForward;
  if (name == "reverse") return ProxKL::kReverse;
  ThrowInvalid(field, fmt::format("must be \"forward\" or \"reverse\" (got \"{}\")", name));
}

}  // namespace mnemo
