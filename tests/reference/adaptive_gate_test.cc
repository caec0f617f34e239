// Tests of the adaptive gate β_t of eq. 10 (reference/adaptive_gate.h).
#include "reference/adaptive_gate.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;
using ::mnemo::testing::DrawVector;
using ::mnemo::testing::ExpectThrowsNaming;
using ::mnemo::testing::Vec;

// Fixed RapidCheck seed unless RC_PARAMS is set in the environment (read lazily at the first
// property, after static initialisation).
const bool kAdaptiveGateRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1033", /*overwrite=*/0) == 0;
}();

constexpr double kEps = 1e-8;

TEST(AdaptiveGate, GateIsHalfForEmptyMemory) {
  const Eigen::VectorXd empty = Eigen::VectorXd::Zero(3);
  for (double alpha : {-50.0, -1.0, 0.0, 1.0, 7.5, 1e6}) {
    EXPECT_EQ(AdaptiveGate(empty, Vec({0.3, -2.0, 5.0}), alpha, kEps), 0.5) << alpha;
    EXPECT_EQ(AdaptiveGate(empty, empty, alpha, kEps), 0.5) << alpha;
    // A vanishing instantaneous gradient has no direction either.
    EXPECT_EQ(AdaptiveGate(Vec({1.0, 2.0, 3.0}), empty, alpha, kEps), 0.5) << alpha;
  }
  EXPECT_EQ(GateCosine(empty, Vec({1.0, 1.0, 1.0}), kEps), 0.0);
}

TEST(AdaptiveGate, GateMatchesEquationOnAHandExample) {
  // ∇^hist = (3, 4), ∇ = (4, 3): ⟨·,·⟩ = 24, ‖·‖‖·‖ = 25, ε = 1e-3, α = 2.
  const double eps = 1e-3;
  const double c = 24.0 / (25.0 + eps);
  EXPECT_NEAR(GateCosine(Vec({3, 4}), Vec({4, 3}), eps), c, 1e-15);
  EXPECT_NEAR(AdaptiveGate(Vec({3, 4}), Vec({4, 3}), 2.0, eps), 1.0 / (1.0 + std::exp(-2.0 * c)),
              1e-15);
}

TEST(AdaptiveGate, GateIncreasesWithAgreement) {
  // ∇ = e1, ∇^hist at angle φ in the (e1, e2) plane: cosine = cos φ decreases in φ.
  const Eigen::VectorXd grad = Vec({2.0, 0.0, 0.0});
  double previous = 2.0;
  for (int k = 0; k <= 32; ++k) {
    const double phi = M_PI * k / 32.0;
    const Eigen::VectorXd hist = 0.7 * Vec({std::cos(phi), std::sin(phi), 0.0});
    const double beta = AdaptiveGate(hist, grad, 3.0, kEps);
    EXPECT_LT(beta, previous) << "phi = " << phi;  // strictly: α = 3 keeps σ away from the clip
    previous = beta;
  }
  // With α < 0 the gate is reversed: agreement lowers β.
  EXPECT_LT(AdaptiveGate(grad, grad, -3.0, kEps), AdaptiveGate(-grad, grad, -3.0, kEps));
  // With α = 0 the gate is constant 1/2.
  EXPECT_EQ(AdaptiveGate(Vec({1, 2, 3}), grad, 0.0, kEps), 0.5);
}

RC_GTEST_PROP(AdaptiveGate, GateIsMonotoneInCosineForPositiveAlpha, ()) {
  const int n = *rc::gen::inRange(2, 6);
  const Eigen::VectorXd grad = DrawVector(n, -10.0, 10.0);
  const Eigen::VectorXd ortho_raw = DrawVector(n, -10.0, 10.0);
  RC_PRE(grad.norm() > 1e-3);
  // Unit vector orthogonal to ∇ (Gram–Schmidt).
  Eigen::VectorXd ortho = ortho_raw - ortho_raw.dot(grad) / grad.squaredNorm() * grad;
  RC_PRE(ortho.norm() > 1e-3);
  ortho.normalize();
  const Eigen::VectorXd unit = grad.normalized();
  const double alpha = *DoubleInRange(1e-3, 20.0);
  const double radius = *DoubleInRange(1e-2, 10.0);
  const double phi1 = *DoubleInRange(0.0, M_PI);
  const double phi2 = *DoubleInRange(0.0, M_PI);
  RC_PRE(phi1 < phi2);
  auto hist = [&](double phi) { return radius * (std::cos(phi) * unit + std::sin(phi) * ortho); };
  // Smaller angle ⇒ larger cosine ⇒ β no smaller.
  RC_ASSERT(AdaptiveGate(hist(phi1), grad, alpha, kEps) >=
            AdaptiveGate(hist(phi2), grad, alpha, kEps));
}

RC_GTEST_PROP(AdaptiveGate, GateStaysInClipRange, ()) {
  const int n = *rc::gen::inRange(1, 6);
  const Eigen::VectorXd grad = DrawVector(n, -1e3, 1e3);
  const Eigen::VectorXd hist = DrawVector(n, -1e3, 1e3);
  // α up to ±1e6 and ε up to 0.45 so that the clip is active in a good fraction of draws.
  const double alpha = *DoubleInRange(-1e6, 1e6);
  const double eps = *DoubleInRange(1e-12, 0.45);
  const double beta = AdaptiveGate(hist, grad, alpha, eps);
  RC_ASSERT(std::isfinite(beta));
  RC_ASSERT(beta >= eps);
  RC_ASSERT(beta <= 1.0 - eps);
  const double c = GateCosine(hist, grad, eps);
  RC_ASSERT(std::abs(c) <= 1.0);
}

TEST(AdaptiveGate, GateHitsClipBoundsForSaturatedSigmoid) {
  const double eps = 0.05;
  const Eigen::VectorXd g = Vec({1.0, -2.0});
  EXPECT_EQ(AdaptiveGate(g, g, 1e4, eps), 1.0 - eps);
  EXPECT_EQ(AdaptiveGate(-g, g, 1e4, eps), eps);
  EXPECT_EQ(AdaptiveGate(g, g, -1e4, eps), eps);
}

RC_GTEST_PROP(AdaptiveGate, GateInvariantToPositiveScaling, ()) {
  // c(k u, m v) differs from cos(u, v) only through ε: |c − cos| = |cos| ε / (p + ε) ≤ ε / p with
  // p = ‖u‖‖v‖. σ is 1/4-Lipschitz and the clip is 1-Lipschitz, so
  //   |β(k u, m v) − β(u, v)| ≤ |α|/4 (ε/p + ε/p') + rounding.
  const int n = *rc::gen::inRange(1, 6);
  const Eigen::VectorXd u = DrawVector(n, -5.0, 5.0);
  const Eigen::VectorXd v = DrawVector(n, -5.0, 5.0);
  const double k = std::exp(*DoubleInRange(-20.0, 20.0));
  const double m = std::exp(*DoubleInRange(-20.0, 20.0));
  const double alpha = *DoubleInRange(-10.0, 10.0);
  const double eps = 1e-6;
  const double p = u.norm() * v.norm();
  RC_PRE(p > 1e-3);
  const double p_scaled = (k * u).norm() * (m * v).norm();
  const double bound = std::abs(alpha) / 4.0 * (eps / p + eps / p_scaled) + 1e-14;
  const double b0 = AdaptiveGate(u, v, alpha, eps);
  const double b1 = AdaptiveGate(k * u, m * v, alpha, eps);
  RC_LOG() << "b0=" << b0 << " b1=" << b1 << " bound=" << bound;
  RC_ASSERT(std::abs(b1 - b0) <= bound);
}

TEST(AdaptiveGate, GateScaleInvarianceIsBrokenOnlyByEps) {
  // Power-of-two scalings are exact, so with k m = 1 the product p = ‖u‖‖v‖ is unchanged and β is
  // bit-identical. With k m ≠ 1 only the ε term changes: β moves, but within |α|/4 (ε/p + ε/p').
  const Eigen::VectorXd u = Vec({0.3, -1.2, 2.5});
  const Eigen::VectorXd v = Vec({1.1, 0.4, -0.9});
  const double alpha = 1.7;
  const double eps = 1e-12;
  const double b0 = AdaptiveGate(u, v, alpha, eps);
  EXPECT_EQ(AdaptiveGate(1024.0 * u, v / 1024.0, alpha, eps), b0);
  EXPECT_EQ(AdaptiveGate(v / 8.0, 8.0 * u, alpha, eps), AdaptiveGate(v, u, alpha, eps));
  const double b1 = AdaptiveGate(1024.0 * u, 0.25 * v, alpha, eps);
  const double p = u.norm() * v.norm();
  EXPECT_NE(b1, b0);
  EXPECT_LE(std::abs(b1 - b0), alpha / 4.0 * (eps / p + eps / (256.0 * p)) + 1e-16);
}

TEST(AdaptiveGate, SigmoidFiniteForHugeArguments) {
  const double huge = std::numeric_limits<double>::max();
  for (double x : {-huge, -1e308, -1e4, -800.0, -745.0, -710.0, -40.0, 0.0, 40.0, 710.0, 800.0, 1e4,
                   1e308, huge}) {
    const double s = Sigmoid(x);
    EXPECT_TRUE(std::isfinite(s)) << x;
    EXPECT_GE(s, 0.0) << x;
    EXPECT_LE(s, 1.0) << x;
  }
  EXPECT_EQ(Sigmoid(0.0), 0.5);
  EXPECT_EQ(Sigmoid(800.0), 1.0);
  EXPECT_EQ(Sigmoid(-800.0), 0.0);  // e^{−800} is below the smallest subnormal
  // In the left tail σ(x) = e^x (1 + O(e^x)); the naive 1/(1 + e^{−x}) returns 0 at x = −710.
  EXPECT_GT(Sigmoid(-710.0), 0.0);
  EXPECT_NEAR(Sigmoid(-710.0) / std::exp(-710.0), 1.0, 1e-12);
  EXPECT_NEAR(Sigmoid(-40.0) / std::exp(-40.0), 1.0, 1e-15);
  // The gate itself with α at the edge of the double range stays finite and clipped.
  const double eps = 1e-3;
  EXPECT_EQ(AdaptiveGate(Vec({1, 1}), Vec({1, 1}), huge, eps), 1.0 - eps);
  EXPECT_EQ(AdaptiveGate(Vec({1, 1}), Vec({-1, -1}), huge, eps), eps);
}

RC_GTEST_PROP(AdaptiveGate, SigmoidIsSymmetric, ()) {
  const double x = *DoubleInRange(-50.0, 50.0);
  // Each of σ(x), σ(−x) carries a few ulps of rounding (exp, add, divide).
  RC_ASSERT(std::abs(Sigmoid(x) + Sigmoid(-x) - 1.0) <= 4 * std::numeric_limits<double>::epsilon());
}

TEST(AdaptiveGate, GateCosineFiniteForHugeEntries) {
  // ‖u‖‖v‖ overflows to +inf in a naive evaluation; the cosine is still 1.
  const Eigen::VectorXd u = Vec({1e200, 1e200});
  EXPECT_NEAR(GateCosine(u, u, kEps), 1.0, 1e-15);
  EXPECT_NEAR(GateCosine(u, -u, kEps), -1.0, 1e-15);
  EXPECT_NEAR(GateCosine(Vec({1e300, 0.0}), Vec({1e300, 1e300}), kEps), std::sqrt(0.5), 1e-15);
}

TEST(AdaptiveGate, BadInputThrowsNamingField) {
  const Eigen::VectorXd g = Vec({1.0, 2.0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectThrowsNaming([&] { AdaptiveGate(Vec({1.0, 2.0, 3.0}), g, 1.0, kEps); }, "grad_hist");
  ExpectThrowsNaming([&] { AdaptiveGate(Vec({1.0, nan}), g, 1.0, kEps); }, "grad_hist");
  ExpectThrowsNaming([&] { AdaptiveGate(g, Vec({inf, 0.0}), 1.0, kEps); }, "grad");
  ExpectThrowsNaming([&] { AdaptiveGate(Eigen::VectorXd(), Eigen::VectorXd(), 1.0, kEps); },
                     "grad");
  ExpectThrowsNaming([&] { AdaptiveGate(g, g, nan, kEps); }, "alpha");
  ExpectThrowsNaming([&] { AdaptiveGate(g, g, inf, kEps); }, "alpha");
  for (double eps : {0.0, -1e-3, 0.5, 0.7, nan, inf})
    ExpectThrowsNaming([&] { AdaptiveGate(g, g, 1.0, eps); }, "eps");
  ExpectThrowsNaming([&] { GateCosine(g, g, 0.0); }, "eps");
  ExpectThrowsNaming([&] { Sigmoid(nan); }, "x");
}

}  // namespace
}  // namespace mnemo
