#include "theory/gaussian_mixture_w2.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

// Dyadic panels toward u = 0 and u = 1 (see MixtureW2Squared).
constexpr int kPanels = 80;
constexpr std::uintmax_t kRootBudget = 300;

}  // namespace

void GaussianMixture1D::Validate() const {
  RequireNonEmpty(static_cast<Eigen::Index>(weight.size()), "weight");
  RequireSize(static_cast<Eigen::Index>(mean.size()), static_cast<Eigen::Index>(weight.size()),
              "mean");
  RequireSize(static_cast<Eigen::Index>(std.size()), static_cast<Eigen::Index>(weight.size()),
              "std");
  double total = 0.0;
  for (std::size_t i = 0; i < weight.size(); ++i) {
    RequirePositive(weight[i], "weight");
    RequireFinite(mean[i], "mean");
    RequirePositive(std[i], "std");
    total += weight[i];
  }
  if (std::abs(total - 1.0) > 1e-12)
    ThrowInvalid("weight", fmt::format("must sum to 1 (got {})", FormatNumber(total)));
}

double GaussianMixture1D::Mean() const {
  double m = 0.0;
  for (std::size_t i = 0; i < weight.size(); ++i) m += weight[i] * mean[i];  // Σ w_i m_i
  return m;
}

double GaussianMixture1D::Variance() const {
  // Σ w_i (s_i² + (m_i − m̄)²), centred to avoid cancellation.
  const double m = Mean();
  double v = 0.0;
  for (std::size_t i = 0; i < weight.size(); ++i)
    v += weight[i] * (std[i] * std[i] + (mean[i] - m) * (mean[i] - m));
  return v;
}

double GaussianMixture1D::Cdf(double x) const {
  double c = 0.0;  // Σ w_i Φ((x − m_i)/s_i), Φ(z) = ½ erfc(−z/√2)
  for (std::size_t i = 0; i < weight.size(); ++i)
    c += weight[i] * 0.5 * std::erfc(-(x - mean[i]) / (std[i] * std::numbers::sqrt2));
  return c;
}

double GaussianMixture1D::Survival(double x) const {
  double c = 0.0;  // Σ w_i Φ(−(x − m_i)/s_i)
  for (std::size_t i = 0; i < weight.size(); ++i)
    c += weight[i] * 0.5 * std::erfc((x - mean[i]) / (std[i] * std::numbers::sqrt2));
  return c;
}

std::vector<std::size_t> GaussianMixture1D::MeanOrder() const {
  std::vector<std::size_t> order(weight.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return mean[a] < mean[b]; });
  return order;
}

std::vector<double> GaussianMixture1D::CumulativeWeights() const {
  const std::vector<std::size_t> order = MeanOrder();
  std::vector<double> c(order.size() + 1, 0.0);
  for (std::size_t k = 0; k + 1 < order.size(); ++k) c[k + 1] = c[k] + weight[order[k]];
  c.back() = 1.0;  // c_0 = 0 and c_n = 1 exactly
  return c;
}

double GaussianMixture1D::QuantileFrom(std::size_t k, double offset) const {
  const std::vector<std::size_t> order = MeanOrder();
  MNEMO_CHECK(k <= order.size()) << "breakpoint index " << k;
  // Bracket: 40 standard deviations beyond every component (Φ(−40) underflows to 0).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, scale = 0.0;
  for (std::size_t i = 0; i < weight.size(); ++i) {
    lo = std::min(lo, mean[i] - 40.0 * std[i]);
    hi = std::max(hi, mean[i] + 40.0 * std[i]);
    scale = std::max(scale, std::abs(mean[i]) + std[i]);
  }
  // F(x) − (c_k + offset) = Σ_{j ≥ k} w_j Φ(z_j) − Σ_{j < k} w_j Φ(−z_j) − offset (components in
  // the order of their means, z_j = (x − m_j)/s_j): every term keeps its relative accuracy, so the
  // root is accurate even when c_k + offset is not resolved in double precision (u next to a
  // breakpoint, or next to 1 with k = n).
  const auto f = [&](double x) {
    double sum = -offset;
    for (std::size_t r = 0; r < order.size(); ++r) {
      const std::size_t j = order[r];
      const double z = (x - mean[j]) / (std[j] * std::numbers::sqrt2);
      sum += r < k ? -weight[j] * 0.5 * std::erfc(z) : weight[j] * 0.5 * std::erfc(-z);
    }
    return sum;
  };
  // TOMS 748 to a few ulps (it can stall on the rounding noise below that), then bisection down
  // to adjacent doubles.
  const auto tol = [scale](double a, double b) {
    return std::abs(b - a) <= 16.0 * std::numeric_limits<double>::epsilon() *
                                  std::max({scale, std::abs(a), std::abs(b)});
  };
  std::uintmax_t iters = kRootBudget;
  auto [a, b] = boost::math::tools::toms748_solve(f, lo, hi, tol, iters);
  MNEMO_CHECK(iters < kRootBudget)
      << "mixture quantile did not converge at c_" << k << " + " << offset;
  for (int it = 0; it < 64; ++it) {
    const double mid = a + 0.5 * (b - a);
    if (mid <= a || mid >= b) break;
    (f(mid) < 0.0 ? a : b) = mid;
  }
  return 0.5 * (a + b);
}

double GaussianMixture1D::Quantile(double u, bool upper) const {
  MNEMO_CHECK(u > 0.0 && u < 1.0) << "quantile level " << u;
  // Lower: F(x) = c_0 + u; upper: F(x) = c_n − u, i.e. Survival(x) = u.
  return upper ? QuantileFrom(weight.size(), -u) : QuantileFrom(0, u);
}

GaussianMixture1D TwoComponentMixture(double m_a, double s_a, double m_b, double s_b, double eta) {
  RequireInRange(eta, 0.0, 1.0, "eta");
  GaussianMixture1D p;
  if (eta < 1.0) {  // (1 − η) N(m_a, s_a²)
    p.weight.push_back(1.0 - eta);
    p.mean.push_back(m_a);
    p.std.push_back(s_a);
  }
  if (eta > 0.0) {  // η N(m_b, s_b²)
    p.weight.push_back(eta);
    p.mean.push_back(m_b);
    p.std.push_back(s_b);
  }
  p.Validate();
  return p;
}

namespace {

// 8-point Gauss–Legendre on [−1, 1].
constexpr std::array<double, 8> kGlNodes = {
    -0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
    0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kGlWeights = {
    0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
    0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

constexpr int kAdaptiveDepth = 20;

template <typename F>
double GaussLegendre8(const F& f, double a, double b) {
  double sum = 0.0;
  for (std::size_t n = 0; n < kGlNodes.size(); ++n)
    sum += kGlWeights[n] * f(a + 0.5 * (b - a) * (kGlNodes[n] + 1.0));
  return 0.5 * (b - a) * sum;
}

// Bisects [a, b] until the two halves' 8-point rules agree with the whole's to 1e-11 relative or
// abs_density · (b − a) absolute (the rounding floor of the quantiles), at most `depth` levels.
template <typename F>
double AdaptiveGaussLegendre(
    const F& f, double a, double b, double whole, double abs_density, int depth) {
  const double mid = 0.5 * (a + b);
  const double left = GaussLegendre8(f, a, mid), right = GaussLegendre8(f, mid, b);
  const double refined = left + right;
  if (depth <= 0 ||
      std::abs(refined - whole) <= std::max(1e-11 * std::abs(refined), abs_density * (b - a)))
    return refined;
  return AdaptiveGaussLegendre(f, a, mid, left, abs_density, depth - 1) +
         AdaptiveGaussLegendre(f, mid, b, right, abs_density, depth - 1);
}

}  // namespace

double MixtureW2Squared(const GaussianMixture1D& p, const GaussianMixture1D& q) {
  p.Validate();
  q.Validate();
  const std::vector<double> cp = p.CumulativeWeights(), cq = q.CumulativeWeights();
  std::vector<double> levels(cp.begin(), cp.end());  // 0 = u_0 < … < u_n = 1
  levels.insert(levels.end(), cq.begin(), cq.end());
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());

  // A level u as c_k + base of a mixture's own breakpoints: k the last with c_k ≤ u (base = 0
  // when u is one of its breakpoints, so offsets from it stay exact).
  struct Anchor {
    std::size_t k;
    double base;
  };
  const auto anchor = [](const std::vector<double>& c, double u) {
    std::size_t k = 0;
    while (k + 1 < c.size() && c[k + 1] <= u) ++k;
    return Anchor{k, u - c[k]};
  };
  // Integrand scale: (Q_p − Q_q)² ≤ (2 max_i (|m_i| + 40 s_i))² on the levels used.
  double scale = 0.0;
  for (const GaussianMixture1D* m : {&p, &q})
    for (std::size_t i = 0; i < m->weight.size(); ++i)
      scale = std::max(scale, std::abs(m->mean[i]) + m->std[i]);
  const double abs_density = 1e-15 * scale * scale;  // absolute tolerance per unit of u
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < levels.size(); ++i) {
    const double lo = levels[i], hi = levels[i + 1], half = 0.5 * (hi - lo);
    // Each half of [lo, hi] is cut into dyadic panels toward its end level (where Q has a
    // log-type singularity or a jump): offsets [half·2^-(k+1), half·2^-k] from it, down to 2^-80
    // (the quantiles are evaluated relative to the nearest breakpoint, so tiny offsets are
    // resolved). Each panel is integrated adaptively: a narrow component inside a wide one makes Q
    // nearly flat over a stretch of u with kinks at its ends, which a fixed rule does not resolve.
    for (const bool toward_hi : {false, true}) {
      const double level = toward_hi ? hi : lo, sign = toward_hi ? -1.0 : 1.0;
      const Anchor ap = anchor(cp, level), aq = anchor(cq, level);
      // (Q_p − Q_q)² at u = level + sign · offset.
      const auto g = [&](double offset) {
        const double d = p.QuantileFrom(ap.k, ap.base + sign * offset) -
                         q.QuantileFrom(aq.k, aq.base + sign * offset);
        return d * d;
      };
      for (int k = 0; k < kPanels; ++k) {
        const double far = half * std::ldexp(1.0, -k), near = half * std::ldexp(1.0, -k - 1);
        total += AdaptiveGaussLegendre(g, near, far, GaussLegendre8(g, near, far), abs_density,
                                       kAdaptiveDepth);
      }
    }
  }
  return total;
}

double GelbrichW2SquaredLowerBound(const GaussianMixture1D& p, const GaussianMixture1D& q) {
  p.Validate();
  q.Validate();
  const double dm = p.Mean() - q.Mean();                                // mean_p − mean_q
  const double ds = std::sqrt(p.Variance()) - std::sqrt(q.Variance());  // sd_p − sd_q
  return dm * dm + ds * ds;
}

}  // namespace mnemo::theory
