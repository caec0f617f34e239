// Tests of the fused action-gradient ∇_t^all (eq. 9; App. B d_t / App. E eq. 45) in
// reference/gradient_fusion.h.
#include "reference/gradient_fusion.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/adaptive_gate.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;
using ::mnemo::testing::DrawVector;
using ::mnemo::testing::ExpectThrowsNaming;
using ::mnemo::testing::Vec;

// Fixed RapidCheck seed unless RC_PARAMS is set in the environment.
const bool kGradientFusionRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1033", /*overwrite=*/0) == 0;
}();

Eigen::VectorXd NormalVector(int n, Rng& rng) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = rng.Normal();
  return v;
}

GradientFusionOptions GradientFusionTestOptions(FusionForm form,
                                                double alpha = 1.0,
                                                double eps = 1e-8) {
  GradientFusionOptions o;
  o.form = form;
  o.alpha = alpha;
  o.eps = eps;
  return o;
}

TEST(GradientFusion, DefaultsAreRecursiveAdaptive) {
  const GradientFusionOptions o;
  EXPECT_EQ(o.form, FusionForm::kRecursive);
  EXPECT_EQ(o.alpha, 1.0);
  EXPECT_EQ(o.eps, 1e-8);
  EXPECT_FALSE(o.beta.has_value());
  EXPECT_NO_THROW(o.Validate());
}

TEST(GradientFusion, RecursiveFusionIsEmaOfInstantGradients) {
  // Unrolling eq. 9 from ∇_0^all = 0:
  //   ∇_T^all = Σ_{k=1}^T (1 − β_k) (Π_{j=k+1}^T β_j) ∇_k.
  Rng rng(20240611);
  const int d = 4;
  const int steps = 12;
  const GradientFusionOptions options =
      GradientFusionTestOptions(FusionForm::kRecursive, 2.5, 1e-8);
  std::vector<Eigen::VectorXd> grads;
  std::vector<double> betas;
  Eigen::VectorXd fused = Eigen::VectorXd::Zero(d);
  for (int t = 1; t <= steps; ++t) {
    const Eigen::VectorXd grad = NormalVector(d, rng);
    // A retrieved direction correlated with ∇_t, so that β_t varies over (0, 1).
    const Eigen::VectorXd hist = grad + 1.5 * NormalVector(d, rng);
    const FusedGradient out = FuseGradient(grad, hist, fused, options);
    EXPECT_EQ(out.beta, AdaptiveGate(hist, grad, options.alpha, options.eps));
    grads.push_back(grad);
    betas.push_back(out.beta);
    fused = out.fused;
  }
  Eigen::VectorXd closed = Eigen::VectorXd::Zero(d);
  for (int k = 0; k < steps; ++k) {
    double weight = 1.0 - betas[k];
    for (int j = k + 1; j < steps; ++j) weight *= betas[j];
    closed += weight * grads[k];
  }
  EXPECT_LE((fused - closed).norm(), 1e-14 * (1.0 + closed.norm()))
      << "fused = " << fused.transpose() << "\nclosed = " << closed.transpose();
  // The weights sum to 1 − Π β_j: the EMA is biased toward the zero initialisation.
  double weight_sum = 0.0;
  double prod = 1.0;
  for (int k = 0; k < steps; ++k) {
    double weight = 1.0 - betas[k];
    for (int j = k + 1; j < steps; ++j) weight *= betas[j];
    weight_sum += weight;
    prod *= betas[k];
  }
  EXPECT_NEAR(weight_sum, 1.0 - prod, 1e-14);
}

TEST(GradientFusion, RecursiveFirstStepShrinksInstantGradient) {
  // At t = 1, ∇_0^all = 0, so ∇_1^all = (1 − β_1) ∇_1; with empty memory β_1 = 1/2.
  const Eigen::VectorXd grad = Vec({2.0, -4.0});
  const FusedGradient out = FuseGradient(grad, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2),
                                         GradientFusionTestOptions(FusionForm::kRecursive));
  EXPECT_EQ(out.beta, 0.5);
  EXPECT_EQ(out.fused, Vec({1.0, -2.0}));
}

RC_GTEST_PROP(GradientFusion, ConvexFusionIsConvexCombination, ()) {
  const int n = *rc::gen::inRange(1, 6);
  const Eigen::VectorXd grad = DrawVector(n, -100.0, 100.0);
  const Eigen::VectorXd hist = DrawVector(n, -100.0, 100.0);
  const Eigen::VectorXd prev = DrawVector(n, -100.0, 100.0);
  const double alpha = *DoubleInRange(-20.0, 20.0);
  const double eps = *DoubleInRange(1e-10, 0.4);
  const FusedGradient out =
      FuseGradient(grad, hist, prev, GradientFusionTestOptions(FusionForm::kConvex, alpha, eps));
  RC_ASSERT(out.beta == AdaptiveGate(hist, grad, alpha, eps));
  RC_ASSERT(out.beta >= eps);
  RC_ASSERT(out.beta <= 1.0 - eps);
  for (int i = 0; i < n; ++i) {
    const double lo = std::min(grad[i], hist[i]);
    const double hi = std::max(grad[i], hist[i]);
    const double tol = 1e-13 * (1.0 + std::abs(hi) + std::abs(lo));
    // Each coordinate lies between ∇_t and ∇_t^hist ...
    RC_ASSERT(out.fused[i] >= lo - tol);
    RC_ASSERT(out.fused[i] <= hi + tol);
    // ... at the fraction β of the way from ∇_t to ∇_t^hist; ∇_{t−1}^all plays no part.
    RC_ASSERT(std::abs(out.fused[i] - (grad[i] + out.beta * (hist[i] - grad[i]))) <= tol);
  }
}

TEST(GradientFusion, ConvexIgnoresPreviousFusedDirection) {
  const Eigen::VectorXd grad = Vec({1.0, 2.0, -1.0});
  const Eigen::VectorXd hist = Vec({0.5, 2.5, 0.0});
  const auto o = GradientFusionTestOptions(FusionForm::kConvex, 1.3);
  EXPECT_EQ(FuseGradient(grad, hist, Vec({0, 0, 0}), o).fused,
            FuseGradient(grad, hist, Vec({9, -7, 3}), o).fused);
}

TEST(GradientFusion, FixedBetaOverridesGate) {
  const Eigen::VectorXd grad = Vec({1.0, -2.0, 0.5});
  const Eigen::VectorXd hist = Vec({-3.0, 1.0, 4.0});
  const Eigen::VectorXd prev = Vec({0.25, 0.75, -1.5});
  for (FusionForm form : {FusionForm::kRecursive, FusionForm::kConvex}) {
    GradientFusionOptions o = GradientFusionTestOptions(form, 5.0);
    o.beta = 0.3;
    const FusedGradient out = FuseGradient(grad, hist, prev, o);
    EXPECT_EQ(out.beta, 0.3) << ToString(form);
    EXPECT_NE(out.beta, AdaptiveGate(hist, grad, 5.0, 1e-8));
    const Eigen::VectorXd expected = form == FusionForm::kRecursive
                                         ? Eigen::VectorXd(0.3 * prev + 0.7 * grad)
                                         : Eigen::VectorXd(0.7 * grad + 0.3 * hist);
    EXPECT_LE((out.fused - expected).norm(), 1e-15 * expected.norm()) << ToString(form);
  }
  // The endpoints β ∈ {0, 1} are allowed (the clip of eq. 10 does not apply to a fixed β).
  GradientFusionOptions o = GradientFusionTestOptions(FusionForm::kRecursive);
  o.beta = 0.0;
  EXPECT_EQ(FuseGradient(grad, hist, prev, o).fused, grad);
  o.beta = 1.0;
  EXPECT_EQ(FuseGradient(grad, hist, prev, o).fused, prev);
  o.form = FusionForm::kConvex;
  EXPECT_EQ(FuseGradient(grad, hist, prev, o).fused, hist);
  o.beta = 0.0;
  EXPECT_EQ(FuseGradient(grad, hist, prev, o).fused, grad);
}

TEST(GradientFusion, RecursiveIgnoresHistExceptThroughBeta) {
  // ∇_t, ∇_{t−1}^all in span{e1, e2}; ∇_t^hist has an e3 component. Under eq. 9 the fused
  // direction stays in span{e1, e2}, whatever ∇^hist is; under App. B/E it does not.
  const Eigen::VectorXd grad = Vec({1.0, 0.5, 0.0});
  const Eigen::VectorXd prev = Vec({-0.2, 1.0, 0.0});
  const Eigen::VectorXd hist = Vec({0.8, 0.1, 3.0});
  const auto recursive = GradientFusionTestOptions(FusionForm::kRecursive, 4.0);
  const FusedGradient r = FuseGradient(grad, hist, prev, recursive);
  EXPECT_EQ(r.fused[2], 0.0);
  const double beta = AdaptiveGate(hist, grad, 4.0, 1e-8);
  EXPECT_EQ(r.beta, beta);
  EXPECT_LE((r.fused - (beta * prev + (1.0 - beta) * grad)).norm(), 1e-15);
  const FusedGradient c =
      FuseGradient(grad, hist, prev, GradientFusionTestOptions(FusionForm::kConvex, 4.0));
  EXPECT_GT(std::abs(c.fused[2]), 0.1);

  // Two retrieved directions with the same gate give the same fused direction; with a fixed β
  // the retrieved direction is irrelevant.
  GradientFusionOptions fixed = recursive;
  fixed.beta = 0.4;
  EXPECT_EQ(FuseGradient(grad, hist, prev, fixed).fused,
            FuseGradient(grad, Vec({-5.0, 2.0, -1.0}), prev, fixed).fused);
  // Rotating ∇^hist about the ∇_t axis preserves ⟨∇^hist, ∇_t⟩ and ‖∇^hist‖.
  const Eigen::VectorXd g = Vec({1.0, 0.0, 0.0});
  const Eigen::VectorXd h1 = Vec({0.5, 2.0, 0.0});
  const Eigen::VectorXd h2 = Vec({0.5, 0.0, 2.0});
  EXPECT_EQ(FuseGradient(g, h1, prev, recursive).fused, FuseGradient(g, h2, prev, recursive).fused);
}

RC_GTEST_PROP(GradientFusion, RecursiveFusionIsConvexInPreviousAndInstant, ()) {
  const int n = *rc::gen::inRange(1, 6);
  const Eigen::VectorXd grad = DrawVector(n, -100.0, 100.0);
  const Eigen::VectorXd hist = DrawVector(n, -100.0, 100.0);
  const Eigen::VectorXd prev = DrawVector(n, -100.0, 100.0);
  const double alpha = *DoubleInRange(-20.0, 20.0);
  const FusedGradient out =
      FuseGradient(grad, hist, prev, GradientFusionTestOptions(FusionForm::kRecursive, alpha));
  RC_ASSERT(out.beta == AdaptiveGate(hist, grad, alpha, 1e-8));
  for (int i = 0; i < n; ++i) {
    const double tol = 1e-13 * (1.0 + std::abs(grad[i]) + std::abs(prev[i]));
    RC_ASSERT(std::abs(out.fused[i] - (grad[i] + out.beta * (prev[i] - grad[i]))) <= tol);
  }
}

TEST(GradientFusion, FormNamesRoundTrip) {
  for (FusionForm form : {FusionForm::kRecursive, FusionForm::kConvex})
    EXPECT_EQ(ParseFusionForm(ToString(form)), form);
  EXPECT_STREQ(ToString(FusionForm::kRecursive), "recursive");
  EXPECT_STREQ(ToString(FusionForm::kConvex), "convex");
  ExpectThrowsNaming([] { ParseFusionForm("ema"); }, "form");
  ExpectThrowsNaming([] { ParseFusionForm("Convex", "fusion.form"); }, "fusion.form");
}

TEST(GradientFusion, BadInputThrowsNamingField) {
  const Eigen::VectorXd g = Vec({1.0, 2.0});
  const Eigen::VectorXd z = Vec({0.0, 0.0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (FusionForm form : {FusionForm::kRecursive, FusionForm::kConvex}) {
    const auto o = GradientFusionTestOptions(form);
    ExpectThrowsNaming([&] { FuseGradient(g, Vec({1.0}), z, o); }, "grad_hist");
    ExpectThrowsNaming([&] { FuseGradient(g, z, Vec({1.0, 2.0, 3.0}), o); }, "grad_all_prev");
    ExpectThrowsNaming(
        [&] { FuseGradient(Eigen::VectorXd(), Eigen::VectorXd(), Eigen::VectorXd(), o); }, "grad");
    ExpectThrowsNaming([&] { FuseGradient(Vec({nan, 1.0}), z, z, o); }, "grad");
    ExpectThrowsNaming([&] { FuseGradient(g, Vec({0.0, inf}), z, o); }, "grad_hist");
    ExpectThrowsNaming([&] { FuseGradient(g, z, Vec({-inf, 0.0}), o); }, "grad_all_prev");
    for (double alpha : {nan, inf, -inf})
      ExpectThrowsNaming([&] { FuseGradient(g, z, z, GradientFusionTestOptions(form, alpha)); },
                         "alpha");
    for (double eps : {0.0, -1.0, 0.5, nan})
      ExpectThrowsNaming([&] { FuseGradient(g, z, z, GradientFusionTestOptions(form, 1.0, eps)); },
                         "eps");
    for (double beta : {-1e-12, 1.0 + 1e-12, nan, inf}) {
      GradientFusionOptions bad = o;
      bad.beta = beta;
      ExpectThrowsNaming([&] { bad.Validate(); }, "beta");
      ExpectThrowsNaming([&] { FuseGradient(g, z, z, bad); }, "beta");
    }
  }
  GradientFusionOptions bad_form;
  bad_form.form = static_cast<FusionForm>(7);
  ExpectThrowsNaming([&] { bad_form.Validate(); }, "form");
}

}  // namespace
}  // namespace mnemo
