// Properties of the Wasserstein–KL prox over diagonal Gaussians (eq. 15, forward KL, closed form;
// App. C's M_π, reverse KL, bracketed root find): stationarity, optimality against perturbations
// and against a dense grid, the two ρ limits with their first-order rates, the non-convexity of the
// reverse objective (several local minima, a minimiser that jumps with the anchor), and bad input.
#include "reference/gaussian_prox.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_w2.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kGaussianProxRapidCheckSeed = [] { return setenv("RC_PARAMS", "seed=1515", 0) == 0; }();

constexpr ProxKL kBoth[] = {ProxKL::kForward, ProxKL::kReverse};
using ::mnemo::testing::kInf;

DiagGaussian Gaussian1D(double m, double s) {
  return DiagGaussian{Eigen::VectorXd::Constant(1, m), Eigen::VectorXd::Constant(1, s)};
}

// μ_j ~ N(0, 1), σ_j = 10^U with U uniform on [−1, 1): a spread of scales.
DiagGaussian GaussianProxRandomGaussian(Eigen::Index d, Rng& rng) {
  DiagGaussian g{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (Eigen::Index j = 0; j < d; ++j) {
    g.mean(j) = rng.Normal();
    g.std(j) = std::pow(10.0, 2.0 * rng.Uniform01() - 1.0);
  }
  return g;
}

double GaussianProxRandomRho(Rng& rng) {
  return std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
}  // [1e-2, 1e2)

double Objective(const DiagGaussian& pi,
                 const DiagGaussian& hist,
                 const DiagGaussian& anchor,
                 double rho,
                 ProxKL direction) {
  return GaussianProxObjective(pi, hist, anchor, rho, direction);
}

// One coordinate of the objective written out here, independently of the library:
//   (m − m_h)² + (s − s_h)² + ρ KL, with KL(p‖q) = log(s_q/s_p) + (s_p² + (m_p − m_q)²)/(2s_q²) −
//   ½.
double ObjectiveByHand(double m,
                       double s,
                       double m_h,
                       double s_h,
                       double m_a,
                       double s_a,
                       double rho,
                       ProxKL direction) {
  const auto kl = [](double mp, double sp, double mq, double sq) {
    return std::log(sq / sp) + (sp * sp + (mp - mq) * (mp - mq)) / (2.0 * sq * sq) - 0.5;
  };
  const double w2 = (m - m_h) * (m - m_h) + (s - s_h) * (s - s_h);
  return w2 + rho * (direction == ProxKL::kForward ? kl(m, s, m_a, s_a) : kl(m_a, s_a, m, s));
}

// For fixed s the objective is a quadratic in m (both W_2² and either KL are quadratic in the
// mean), so its minimum over m is the vertex of the parabola through three values of `f`.
template <typename F>
double MinOverMean(F f, double m_h, double m_a) {
  const double x0 = std::min(m_h, m_a) - 1.0, x2 = std::max(m_h, m_a) + 1.0;
  const double x1 = 0.5 * (x0 + x2), h = x1 - x0;
  const double f0 = f(x0), f1 = f(x1), f2 = f(x2);
  const double curvature = (f0 - 2.0 * f1 + f2) / (h * h);  // f'' (exact for a quadratic)
  const double slope = (f2 - f0) / (2.0 * h);               // f'(x1)
  return f(x1 - slope / curvature);
}

// The reverse objective profiled over m, on a geometric grid of s, from ObjectiveByHand only.
struct Profile {
  std::vector<double> s, g;
  std::vector<int> local_minima;  // grid indices k with g_{k−1} > g_k <= g_{k+1}
  int argmin = 0;
};

Profile ReverseProfileOnGrid(double m_h, double s_h, double m_a, double s_a, double rho, int n) {
  Profile p;
  const double lo = 1e-3 * std::min(s_h, s_a);
  const double hi = 10.0 * (s_h + s_a + std::abs(m_h - m_a) + std::sqrt(rho));
  for (int k = 0; k < n; ++k) {
    const double s = lo * std::pow(hi / lo, static_cast<double>(k) / (n - 1));
    p.s.push_back(s);
    p.g.push_back(MinOverMean(
        [&](double m) { return ObjectiveByHand(m, s, m_h, s_h, m_a, s_a, rho, ProxKL::kReverse); },
        m_h, m_a));
    if (p.g.back() < p.g[p.argmin]) p.argmin = k;
  }
  for (int k = 1; k + 1 < n; ++k)
    if (p.g[k - 1] > p.g[k] && p.g[k] <= p.g[k + 1]) p.local_minima.push_back(k);
  return p;
}

// Central differences of the objective in (m_j, s_j), step h_j = 1e-5 · s_j (≈ ε^{1/3} scale:
// truncation O(h²) and rounding O(ε f / h) both ≈ 1e-10 relative).
Eigen::VectorXd GaussianProxFiniteDifferenceGradient(const DiagGaussian& pi,
                                                     const DiagGaussian& hist,
                                                     const DiagGaussian& anchor,
                                                     double rho,
                                                     ProxKL direction) {
  const Eigen::Index d = pi.dim();
  Eigen::VectorXd grad(2 * d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double h = 1e-5 * pi.std(j);
    for (int which = 0; which < 2; ++which) {
      DiagGaussian plus = pi, minus = pi;
      (which == 0 ? plus.mean : plus.std)(j) += h;
      (which == 0 ? minus.mean : minus.std)(j) -= h;
      grad(2 * j + which) = (Objective(plus, hist, anchor, rho, direction) -
                             Objective(minus, hist, anchor, rho, direction)) /
                            (2.0 * h);
    }
  }
  return grad;
}

TEST(GaussianProx, ObjectiveMatchesTheDefiningFormula) {
  Rng rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const DiagGaussian pi = GaussianProxRandomGaussian(1, rng),
                       hist = GaussianProxRandomGaussian(1, rng),
                       anchor = GaussianProxRandomGaussian(1, rng);
    const double rho = GaussianProxRandomRho(rng);
    for (ProxKL dir : kBoth) {
      const double expected = ObjectiveByHand(pi.mean(0), pi.std(0), hist.mean(0), hist.std(0),
                                              anchor.mean(0), anchor.std(0), rho, dir);
      EXPECT_NEAR(Objective(pi, hist, anchor, rho, dir), expected, 1e-12 * (1.0 + expected));
    }
  }
}

TEST(GaussianProx, ProxSatisfiesFirstOrderConditions) {
  Rng rng(2);
  for (ProxKL dir : kBoth) {
    for (int trial = 0; trial < 200; ++trial) {
      const DiagGaussian hist = GaussianProxRandomGaussian(3, rng),
                         anchor = GaussianProxRandomGaussian(3, rng);
      const double rho = GaussianProxRandomRho(rng);
      const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
      const Eigen::VectorXd grad =
          GaussianProxFiniteDifferenceGradient(r.minimiser, hist, anchor, rho, dir);
      // Scale-free stationarity: |∂f/∂m_j| s_j and |∂f/∂s_j| s_j relative to 1 + f. A minimiser
      // displaced by Δ has a gradient ≈ f'' Δ, so 1e-7 detects Δ/s ≳ 1e-7; the FD error is ≈1e-10.
      for (Eigen::Index j = 0; j < 3; ++j)
        for (int which = 0; which < 2; ++which)
          EXPECT_LE(std::abs(grad(2 * j + which)) * r.minimiser.std(j), 1e-7 * (1.0 + r.objective))
              << ToString(dir) << " trial " << trial << " coordinate " << j << " rho " << rho;
      // The check has power: one percent away from π* the gradient is far from zero.
      DiagGaussian off = r.minimiser;
      off.std(0) *= 1.01;
      const Eigen::VectorXd grad_off =
          GaussianProxFiniteDifferenceGradient(off, hist, anchor, rho, dir);
      EXPECT_GT(std::abs(grad_off(1)) * off.std(0), 1e-5 * (1.0 + r.objective));
    }
  }
}

TEST(GaussianProx, ResultFieldsAreTheTermsAtTheMinimiser) {
  Rng rng(3);
  for (ProxKL dir : kBoth) {
    const DiagGaussian hist = GaussianProxRandomGaussian(4, rng),
                       anchor = GaussianProxRandomGaussian(4, rng);
    const double rho = 0.7;
    const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
    EXPECT_DOUBLE_EQ(r.w2_squared, GaussianW2Squared(r.minimiser, hist));
    EXPECT_DOUBLE_EQ(r.kl, dir == ProxKL::kForward ? GaussianKL(r.minimiser, anchor)
                                                   : GaussianKL(anchor, r.minimiser));
    EXPECT_DOUBLE_EQ(r.objective, Objective(r.minimiser, hist, anchor, rho, dir));
    if (dir == ProxKL::kForward) {
      EXPECT_EQ(r.root_finds, 0);
    } else {
      EXPECT_GE(r.root_finds, 4);  // at least one per coordinate
    }
  }
}

TEST(GaussianProx, ProxBeatsRandomPerturbations) {
  Rng rng(4);
  for (ProxKL dir : kBoth) {
    for (int trial = 0; trial < 100; ++trial) {
      const DiagGaussian hist = GaussianProxRandomGaussian(2, rng),
                         anchor = GaussianProxRandomGaussian(2, rng);
      const double rho = GaussianProxRandomRho(rng);
      const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
      for (int p = 0; p < 50; ++p) {
        // Perturbations of every size from 1e-6 to 1 in (m, log s): global, not only local.
        const double scale = std::pow(10.0, -6.0 * rng.Uniform01());
        DiagGaussian q = r.minimiser;
        for (Eigen::Index j = 0; j < 2; ++j) {
          q.mean(j) += scale * rng.Normal();
          q.std(j) *= std::exp(scale * rng.Normal());
        }
        // Rounding of the objective itself: a few ulps of its magnitude.
        EXPECT_LE(r.objective, Objective(q, hist, anchor, rho, dir) + 1e-14 * (1.0 + r.objective))
            << ToString(dir) << " trial " << trial << " scale " << scale;
      }
    }
  }
}

// Gradient of a KL term in (m, s) at `at` by central differences (independent of the prox code).
Eigen::Vector2d KLGradient1D(const DiagGaussian& at, const DiagGaussian& anchor, ProxKL dir) {
  const auto kl = [&](double m, double s) {
    return dir == ProxKL::kForward ? GaussianKL(Gaussian1D(m, s), anchor)
                                   : GaussianKL(anchor, Gaussian1D(m, s));
  };
  const double m = at.mean(0), s = at.std(0), h = 1e-6 * s;
  return {(kl(m + h, s) - kl(m - h, s)) / (2 * h), (kl(m, s + h) - kl(m, s - h)) / (2 * h)};
}

TEST(GaussianProx, ProxTendsToHistAsRhoToZero) {
  // In (m, s), W_2² = |x − x_h|² has Hessian 2I, so π* = hist − (ρ/2) ∇KL(hist) + O(ρ²).
  const DiagGaussian hist = Gaussian1D(0.4, 0.8), anchor = Gaussian1D(-0.3, 1.3);
  for (ProxKL dir : kBoth) {
    const Eigen::Vector2d rate = -0.5 * KLGradient1D(hist, anchor, dir);
    double previous = std::numeric_limits<double>::infinity();
    for (double rho : {1e-1, 1e-2, 1e-3, 1e-4, 1e-5}) {
      const DiagGaussian p = GaussianProx(hist, anchor, rho, dir).minimiser;
      const Eigen::Vector2d step((p.mean(0) - hist.mean(0)) / rho, (p.std(0) - hist.std(0)) / rho);
      const double error = (step - rate).norm();
      // The next term is (ρ²/4) ∇²KL ∇KL, a relative error ≈ (ρ/2)‖∇²KL(hist)‖ ≤ 8ρ here
      // (‖∇²KL‖ ≤ 15 for this instance, both directions).
      EXPECT_LE(error, 10.0 * rho * rate.norm()) << ToString(dir) << " rho " << rho;
      EXPECT_LT(std::sqrt(GaussianW2Squared(p, hist)), previous);
      previous = std::sqrt(GaussianW2Squared(p, hist));
    }
    EXPECT_LE(previous, 1e-5 * rate.norm() * (1.0 + 10.0 * 1e-5));  // ρ‖rate‖ at ρ = 1e-5
  }
}

TEST(GaussianProx, ProxTendsToAnchorAsRhoToInfinity) {
  // Both KLs have the Fisher information F = diag(1/s_a², 2/s_a²) as Hessian at π = anchor, so
  // π* = anchor − (1/ρ) F⁻¹ ∇W_2²(anchor) + O(ρ⁻²), ∇W_2² = 2(anchor − hist).
  const DiagGaussian hist = Gaussian1D(0.4, 0.8), anchor = Gaussian1D(-0.3, 1.3);
  const double sa2 = anchor.std(0) * anchor.std(0);
  const Eigen::Vector2d rate(-2.0 * sa2 * (anchor.mean(0) - hist.mean(0)),
                             -sa2 * (anchor.std(0) - hist.std(0)));
  for (ProxKL dir : kBoth) {
    for (double rho : {1e1, 1e2, 1e3, 1e4, 1e5}) {
      const DiagGaussian p = GaussianProx(hist, anchor, rho, dir).minimiser;
      const Eigen::Vector2d step(rho * (p.mean(0) - anchor.mean(0)),
                                 rho * (p.std(0) - anchor.std(0)));
      EXPECT_LE((step - rate).norm(), 20.0 / rho * rate.norm() + 1e-6)
          << ToString(dir) << " rho " << rho;
    }
    const DiagGaussian far = GaussianProx(hist, anchor, 1e8, dir).minimiser;
    EXPECT_LT(std::sqrt(GaussianW2Squared(far, anchor)), 1e-7);
  }
}

// 1-D reverse instances (m_h, s_h, m_a, s_a, ρ). The first four have two local minima of the
// profile g(s) (found by the scan in ReverseObjectiveHasSeveralLocalMinima): in the first, third
// and fourth the global one is the wide branch far from the anchor, in the second it is the narrow
// branch at the anchor; the fifth is within 1e-3 of the tie of the second family.
struct GaussianProxInstance {
  double m_h, s_h, m_a, s_a, rho;
};
constexpr GaussianProxInstance kAdversarial[] = {
    {1.5, 4.7, 0.0, 0.05, 3.0},       {14.0, 0.03, 0.0, 0.15, 44.0},
    {5.0, 0.5, 0.0, 0.04, 1.3},       {2.0, 3.0, 0.0, 0.01, 0.3},
    {16.8163, 0.03, 0.0, 0.15, 44.0}, {16.8183, 0.03, 0.0, 0.15, 44.0},
    {0.0, 1.0, 0.0, 1.0, 1.0},        {3.0, 1e-3, -3.0, 1e-3, 1e-4},
    {1e-3, 1e2, 0.0, 1e-2, 1e2},      {-40.0, 0.2, 40.0, 0.2, 5.0},
};

void ExpectGlobalOnGrid(const GaussianProxInstance& in, int n) {
  const Profile p = ReverseProfileOnGrid(in.m_h, in.s_h, in.m_a, in.s_a, in.rho, n);
  const GaussianProxResult r = GaussianProx(Gaussian1D(in.m_h, in.s_h), Gaussian1D(in.m_a, in.s_a),
                                            in.rho, ProxKL::kReverse);
  const double grid_min = p.g[p.argmin];
  // The grid value is an upper bound on the global minimum; allow rounding only.
  EXPECT_LE(r.objective, grid_min + 1e-12 * (1.0 + std::abs(grid_min)))
      << "m_h " << in.m_h << " s_h " << in.s_h << " m_a " << in.m_a << " s_a " << in.s_a << " rho "
      << in.rho;
  // The minimiser sits in the grid argmin's basin: within two grid cells of it, unless another
  // grid-local minimum is as good to within the objective's grid resolution.
  double runner_up = std::numeric_limits<double>::infinity();
  for (int k : p.local_minima)
    if (std::abs(k - p.argmin) > 2) runner_up = std::min(runner_up, p.g[k]);
  if (runner_up > grid_min + 1e-6 * (1.0 + grid_min)) {
    const double cell = std::pow(p.s[1] / p.s[0], 2.0);
    EXPECT_GT(r.minimiser.std(0), p.s[p.argmin] / cell);
    EXPECT_LT(r.minimiser.std(0), p.s[p.argmin] * cell);
  }
}

TEST(GaussianProx, ReverseProxIsGlobalMinimiser) {
  for (const GaussianProxInstance& in : kAdversarial) ExpectGlobalOnGrid(in, 20000);
  Rng rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const GaussianProxInstance in{3.0 * rng.Normal(), std::pow(10.0, 3.0 * rng.Uniform01() - 2.0),
                                  3.0 * rng.Normal(), std::pow(10.0, 3.0 * rng.Uniform01() - 2.0),
                                  std::pow(10.0, 4.0 * rng.Uniform01() - 2.0)};
    ExpectGlobalOnGrid(in, 4000);
  }
}

TEST(GaussianProx, ReverseObjectiveHasSeveralLocalMinima) {
  // The reverse objective is not jointly convex: profiled over m it is
  //   g(s) = ρδ²/(2s² + ρ) + (s − s_h)² + ρ log(s/s_a) + ρ s_a²/(2s²) − ρ/2,  δ = m_h − m_a,
  // whose first term is a decreasing step of height ρδ²/ρ = δ². Scan random instances for profiles
  // with two local minima and check that the prox picks the lower one in every case found.
  Rng rng(6);
  int several = 0, narrow_wins = 0, wide_wins = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const GaussianProxInstance in{std::pow(10.0, 3.0 * rng.Uniform01() - 1.0),
                                  std::pow(10.0, 3.0 * rng.Uniform01() - 2.0), 0.0,
                                  std::pow(10.0, 3.0 * rng.Uniform01() - 2.0),
                                  std::pow(10.0, 4.0 * rng.Uniform01() - 2.0)};
    const Profile p = ReverseProfileOnGrid(in.m_h, in.s_h, in.m_a, in.s_a, in.rho, 3000);
    if (p.local_minima.size() < 2) continue;
    ++several;
    // "Narrow" wins when the global minimum is the local minimum of least s.
    (p.argmin == p.local_minima.front() ? narrow_wins : wide_wins)++;
    ExpectGlobalOnGrid(in, 3000);
  }
  // The scan finds ~10% of such instances; both branches win in some of them, so neither a
  // local search from the anchor nor one from the history is a global method.
  EXPECT_GE(several, 20);
  EXPECT_GE(narrow_wins, 1);
  EXPECT_GE(wide_wins, 1);
}

TEST(GaussianProx, ReverseMinimiserJumpsWhenTheAnchorCrossesATie) {
  // Witness for the audit of Lemma C.1: a single-Gaussian history (so ν_t = B_t and ε_t = 0) and
  // two anchors 2e-9 apart in mean whose reverse prox points are W_2-far apart: M_π is
  // discontinuous in the anchor, so no modulus γ_M < 1 (or any finite one) bounds W_2(M[π], M[π'])
  // / W_2(π, π').
  const DiagGaussian hist = Gaussian1D(0.0, 0.03);
  const auto prox = [&](double m_a) {
    return GaussianProx(hist, Gaussian1D(m_a, 0.15), 44.0, ProxKL::kReverse).minimiser;
  };
  // Bisection on the anchor mean for the tie between the narrow and the wide branch.
  double lo = -16.8, hi = -16.84;  // lo: narrow branch (s* ≈ 0.15); hi: wide branch (s* > 1)
  ASSERT_LT(prox(lo).std(0), 1.0);
  ASSERT_GT(prox(hi).std(0), 1.0);
  for (int it = 0; it < 60 && std::abs(hi - lo) > 2e-9; ++it) {
    const double mid = 0.5 * (lo + hi);
    (prox(mid).std(0) < 1.0 ? lo : hi) = mid;
  }
  const double anchor_gap = std::abs(hi - lo);
  const double prox_gap = std::sqrt(GaussianW2Squared(prox(lo), prox(hi)));
  EXPECT_LE(anchor_gap, 2e-9);
  EXPECT_GT(prox_gap, 5.0);
  EXPECT_GT(prox_gap / anchor_gap, 1e9);
}

TEST(GaussianProx, AnchorSensitivityTendsToOneAsRhoGrows) {
  // As ρ → ∞ the prox tends to the anchor, so its Lipschitz constant in the anchor tends to 1 (not
  // to 0 as γ_M = 1/(1 + λ) in Lemma C.1 would have it). Forward, means only: ∂m*/∂m_a =
  // ρ/(2 s_a² + ρ). Checked by moving the anchor mean by h and measuring W_2 of the two proxes.
  const DiagGaussian hist = Gaussian1D(0.5, 0.7);
  for (ProxKL dir : kBoth) {
    double previous = 0.0;
    for (double rho : {0.1, 1.0, 10.0, 100.0, 1000.0}) {
      const double h = 1e-6;
      const DiagGaussian a = GaussianProx(hist, Gaussian1D(0.0, 1.0), rho, dir).minimiser;
      const DiagGaussian b = GaussianProx(hist, Gaussian1D(h, 1.0), rho, dir).minimiser;
      const double ratio = std::sqrt(GaussianW2Squared(a, b)) / h;
      if (dir == ProxKL::kForward) {
        EXPECT_NEAR(ratio, rho / (2.0 + rho), 1e-6);
      }
      EXPECT_GT(ratio, previous) << ToString(dir) << " rho " << rho;
      if (rho >= 10.0) {
        EXPECT_GT(ratio, 1.0 / (1.0 + rho)) << ToString(dir) << " rho " << rho;
      }
      previous = ratio;
    }
    EXPECT_GT(previous, 0.99);
  }
}

TEST(GaussianProx, ProxSeparatesOverCoordinates) {
  Rng rng(7);
  for (ProxKL dir : kBoth) {
    const DiagGaussian hist = GaussianProxRandomGaussian(5, rng),
                       anchor = GaussianProxRandomGaussian(5, rng);
    const GaussianProxResult r = GaussianProx(hist, anchor, 2.5, dir);
    for (Eigen::Index j = 0; j < 5; ++j) {
      const GaussianProxResult rj =
          GaussianProx(Gaussian1D(hist.mean(j), hist.std(j)),
                       Gaussian1D(anchor.mean(j), anchor.std(j)), 2.5, dir);
      EXPECT_EQ(r.minimiser.mean(j), rj.minimiser.mean(0));
      EXPECT_EQ(r.minimiser.std(j), rj.minimiser.std(0));
    }
  }
}

TEST(GaussianProx, BadInputThrowsNamingField) {
  const DiagGaussian good = Gaussian1D(0.0, 1.0);
  const auto expect_throw = [](const std::function<void()>& call, const std::string& field,
                               const std::string& value) {
    ::mnemo::testing::ExpectThrowsNaming(call, field, value);
  };
  for (ProxKL dir : kBoth) {
    for (double rho : {0.0, -1.0}) {
      expect_throw([&] { GaussianProx(good, good, rho, dir); }, "rho", FormatNumber(rho));
      expect_throw([&] { GaussianProxObjective(good, good, good, rho, dir); }, "rho",
                   FormatNumber(rho));
    }
    expect_throw([&] { GaussianProx(good, good, std::nan(""), dir); }, "rho", "nan");
    expect_throw([&] { GaussianProx(good, good, kInf, dir); }, "rho", "inf");
    expect_throw([&] { GaussianProx(Gaussian1D(0.0, 0.0), good, 1.0, dir); }, "hist.std", "0");
    expect_throw([&] { GaussianProx(Gaussian1D(0.0, -2.0), good, 1.0, dir); }, "hist.std", "-2");
    expect_throw([&] { GaussianProx(good, Gaussian1D(std::nan(""), 1.0), 1.0, dir); },
                 "anchor.mean", "nan");
    expect_throw([&] { GaussianProx(good, Gaussian1D(0.0, kInf), 1.0, dir); }, "anchor.std", "inf");
    const DiagGaussian two{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)};
    expect_throw([&] { GaussianProx(good, two, 1.0, dir); }, "anchor.mean", "2");
    expect_throw([&] { GaussianProxObjective(two, good, good, 1.0, dir); }, "pi.mean", "2");
    const DiagGaussian ragged{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(3)};
    expect_throw([&] { GaussianProx(ragged, ragged, 1.0, dir); }, "hist.std", "3");
  }
  expect_throw([] { ParseProxKL("sideways"); }, "kl", "sideways");
  expect_throw([] { ParseProxKL("forward ", "prox.kl"); }, "prox.kl", "forward ");
}

// The requests that used to abort (a MNEMO_CHECK in the reverse search), with the answers
// of the closed-form limits they sit in. ρ → ∞: π* → anchor with s* − s_a ≈ (s_h − s_a) s_a²/ρ
// (first order, ProxTendsToAnchorAsRhoToInfinity), below an ulp of s_a here; s_h ≫ s_a, √ρ: the
// wide minimum s* = s_h + O(ρ/s_h) = s_h in doubles, where KL(anchor ‖ hist) = log(s_h/s_a) +
// s_a²/(2 s_h²) − ½.
TEST(GaussianProx, ExtremeReverseInstancesFollowTheirLimits) {
  const struct {
    double m_h, s_h, m_a, s_a, rho;
  } cases[] = {
      {0.0, 1.0, 0.0, 1.0, 1e300}, {0.0, 0.5, 0.0, 2.0, 1e250}, {0.0, 1e160, 0.0, 1.0, 1.0}};
  for (const auto& c : cases) {
    const GaussianProxResult r =
        GaussianProx(Gaussian1D(c.m_h, c.s_h), Gaussian1D(c.m_a, c.s_a), c.rho, ProxKL::kReverse);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_TRUE(r.message.empty());
    EXPECT_EQ(r.minimiser.mean(0), 0.0);
    EXPECT_EQ(r.minimiser.std(0), c.rho > 1e100 ? c.s_a : c.s_h) << "rho " << c.rho;
    EXPECT_TRUE(std::isfinite(r.objective));
  }
  const GaussianProxResult wide =
      GaussianProx(Gaussian1D(0.0, 1e160), Gaussian1D(0.0, 1.0), 1.0, ProxKL::kReverse);
  EXPECT_NEAR(wide.objective, 160.0 * std::log(10.0) - 0.5, 1e-12);
}

// Where the numbers leave the range of doubles there is no minimiser to return: converged = false,
// the message names the coordinate and the reason, the minimiser and the terms are NaN.
TEST(GaussianProx, UnrepresentableInstancesReportNoMinimiser) {
  DiagGaussian hist{Eigen::Vector2d(0.0, 1e308), Eigen::Vector2d(1.0, 1.0)};
  DiagGaussian anchor{Eigen::Vector2d(0.0, -1e308), Eigen::Vector2d(1.0, 1.0)};
  const GaussianProxResult r = GaussianProx(hist, anchor, 1.0, ProxKL::kReverse);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.message.rfind("coordinate 1:", 0), 0u) << r.message;
  EXPECT_NE(r.message.find("overflows"), std::string::npos) << r.message;
  EXPECT_TRUE(r.minimiser.mean.array().isNaN().all());
  EXPECT_TRUE(r.minimiser.std.array().isNaN().all());
  EXPECT_TRUE(std::isnan(r.objective));
  // The forward closed form at ratios beyond the double range (σ_h/σ_a = 1.8e468,
  // β = ρ/σ_a² = 1e70): k s² − 2 s_h s − ρ = 0 with k = 2 + β and kρ = 1e-180 ≪ s_h², so
  // s* = 2 s_h/k to double precision; m* = 0 (both means 0).
  const double s_h = std::numeric_limits<double>::max();
  const GaussianProxResult f =
      GaussianProx(Gaussian1D(0.0, s_h), Gaussian1D(0.0, 1e-160), 1e-250, ProxKL::kForward);
  ASSERT_TRUE(f.converged) << f.message;
  const double expected = 2.0 * (s_h / (2.0 + (1e-250 / 1e-160) / 1e-160));
  EXPECT_NEAR(f.minimiser.std(0), expected, 1e-14 * expected);
  EXPECT_EQ(f.minimiser.mean(0), 0.0);
  // Ordinary instances converge with an empty message, in both directions.
  for (ProxKL dir : kBoth) {
    const GaussianProxResult ok =
        GaussianProx(Gaussian1D(0.4, 0.8), Gaussian1D(-0.3, 1.3), 2.0, dir);
    EXPECT_TRUE(ok.converged);
    EXPECT_TRUE(ok.message.empty());
  }
}

// Over magnitudes 1e-300..1e300 for every parameter, every converged minimiser is a valid Gaussian
// and no worse than the two obvious candidates, π = hist (objective ρ KL) and π = anchor
// (objective W_2²(anchor, hist)): the search found a minimum at least as deep as both, whatever
// the scales.
TEST(GaussianProx, ProxIsNoWorseThanHistOrAnchorAcrossMagnitudes) {
  Rng rng(8);
  const auto magnitude = [&rng](double lo, double hi) {
    return std::pow(10.0, rng.Uniform(lo, hi));
  };
  int compared = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const double sign_h = rng.Below(2) == 0 ? 1.0 : -1.0, sign_a = rng.Below(2) == 0 ? 1.0 : -1.0;
    const DiagGaussian hist = Gaussian1D(sign_h * magnitude(-300, 300), magnitude(-300, 300));
    const DiagGaussian anchor = Gaussian1D(sign_a * magnitude(-300, 300), magnitude(-300, 300));
    const double rho = magnitude(-300, 300);
    for (ProxKL dir : kBoth) {
      const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
      if (!r.converged) {
        ADD_FAILURE() << ToString(dir) << " trial " << trial << ": " << r.message;
        continue;
      }
      EXPECT_NO_THROW(r.minimiser.Validate()) << ToString(dir) << " trial " << trial;
      if (!std::isfinite(r.objective)) continue;  // an overflowing term: nothing to compare
      for (const DiagGaussian* candidate : {&hist, &anchor}) {
        const double f = Objective(*candidate, hist, anchor, rho, dir);
        if (!std::isfinite(f)) continue;
        ++compared;
        EXPECT_LE(r.objective, f + 1e-12 * std::abs(f))
            << ToString(dir) << " trial " << trial << " hist " << hist.mean(0) << ", "
            << hist.std(0) << " anchor " << anchor.mean(0) << ", " << anchor.std(0) << " rho "
            << rho;
      }
    }
  }
  EXPECT_GT(compared, 1000);
}

TEST(GaussianProx, DirectionNamesRoundTrip) {
  for (ProxKL dir : kBoth) EXPECT_EQ(ParseProxKL(ToString(dir)), dir);
  EXPECT_STREQ(ToString(ProxKL::kForward), "forward");
  EXPECT_STREQ(ToString(ProxKL::kReverse), "reverse");
}

// RapidCheck laws. Doubles are drawn as integers and scaled (gen::inRange<double> does not exist).
rc::Gen<double> Mean() {
  return rc::gen::map(rc::gen::inRange(-300, 301), [](int k) { return k / 100.0; });
}
rc::Gen<double> Scale() {  // 10^[−1.5, 1.5]
  return rc::gen::map(rc::gen::inRange(-150, 151), [](int k) { return std::pow(10.0, k / 100.0); });
}
rc::Gen<ProxKL> Direction() {
  return rc::gen::element(ProxKL::kForward, ProxKL::kReverse);
}

RC_GTEST_PROP(GaussianProxLaws, ProxIsNoWorseThanHistOrAnchor, ()) {
  const DiagGaussian hist = Gaussian1D(*Mean(), *Scale());
  const DiagGaussian anchor = Gaussian1D(*Mean(), *Scale());
  const double rho = *Scale();
  const ProxKL dir = *Direction();
  const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
  const double tol = 1e-14 * (1.0 + r.objective);
  RC_ASSERT(r.objective <= Objective(hist, hist, anchor, rho, dir) + tol);
  RC_ASSERT(r.objective <= Objective(anchor, hist, anchor, rho, dir) + tol);
}

RC_GTEST_PROP(GaussianProxLaws, ProxIsEquivariantUnderTranslationAndScaling, ()) {
  // x ↦ c x + t on all means and c on all stds, with ρ ↦ c² ρ, maps the objective to c² times
  // itself (W_2² scales by c², KL is invariant), so the minimiser maps the same way.
  const DiagGaussian hist = Gaussian1D(*Mean(), *Scale());
  const DiagGaussian anchor = Gaussian1D(*Mean(), *Scale());
  const double rho = *Scale();
  const double c = *Scale(), t = *Mean();
  const ProxKL dir = *Direction();
  const auto map = [&](const DiagGaussian& g) {
    return Gaussian1D(c * g.mean(0) + t, c * g.std(0));
  };
  const GaussianProxResult r = GaussianProx(hist, anchor, rho, dir);
  const GaussianProxResult mapped = GaussianProx(map(hist), map(anchor), c * c * rho, dir);
  const DiagGaussian expected = map(r.minimiser);
  const double scale =
      c * (1.0 + std::abs(hist.mean(0)) + std::abs(anchor.mean(0)) + hist.std(0) + anchor.std(0)) +
      std::abs(t);
  RC_LOG() << "expected " << expected.mean(0) << ", " << expected.std(0) << " got "
           << mapped.minimiser.mean(0) << ", " << mapped.minimiser.std(0);
  RC_ASSERT(std::abs(mapped.minimiser.mean(0) - expected.mean(0)) <= 1e-10 * scale);
  RC_ASSERT(std::abs(mapped.minimiser.std(0) - expected.std(0)) <= 1e-10 * expected.std(0));
  RC_ASSERT(std::abs(mapped.objective - c * c * r.objective) <=
            1e-10 * (1.0 + c * c * r.objective));
}

RC_GTEST_PROP(GaussianProxLaws, ForwardProxIsNoWorseThanTheReverseProxOnItsOwnObjective, ()) {
  // Each direction's minimiser is optimal for its own objective: cross-evaluation can only lose.
  const DiagGaussian hist = Gaussian1D(*Mean(), *Scale());
  const DiagGaussian anchor = Gaussian1D(*Mean(), *Scale());
  const double rho = *Scale();
  const GaussianProxResult fwd = GaussianProx(hist, anchor, rho, ProxKL::kForward);
  const GaussianProxResult rev = GaussianProx(hist, anchor, rho, ProxKL::kReverse);
  RC_ASSERT(fwd.objective <= Objective(rev.minimiser, hist, anchor, rho, ProxKL::kForward) +
                                 1e-14 * (1.0 + fwd.objective));
  RC_ASSERT(rev.objective <= Objective(fwd.minimiser, hist, anchor, rho, ProxKL::kReverse) +
                                 1e-14 * (1.0 + rev.objective));
}

}  // namespace
}  // namespace mnemo
