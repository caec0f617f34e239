// The batched gate, fusion, perturbed action and actor-update direction
// (agents/mnemo/batched_fusion.h) against reference/adaptive_gate.h, gradient_fusion.h,
// perturbed_action.h and actor_update.h called column by column in double on the same
// (float-representable) inputs. Match: |x − y| <= 1e-5 · max(1, |y|).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "agents/mnemo/batched_fusion.h"
#include "core/rng.h"
#include "reference/actor_update.h"
#include "reference/adaptive_gate.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "tests/support/testing.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;
using Eigen::VectorXf;

::testing::AssertionResult Close(double x, double y) {
  if (std::abs(x - y) <= 1e-5 * std::max(1.0, std::abs(y))) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "batched " << x << " vs reference " << y;
}

MatrixXf Gaussian(Index rows, Index cols, double scale, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(scale * rng.Normal());
  return x;
}

// Random gradients with the special columns the gate must handle: zero ∇^hist (empty memory),
// ∇^hist parallel and anti-parallel to ∇ (saturated gate), zero ∇.
struct Gradients {
  MatrixXf grad, hist, prev;
};
Gradients RandomGradients(Rng& rng) {
  const auto d_a = static_cast<Index>(1 + rng.Below(6));
  const auto batch = static_cast<Index>(4 + rng.Below(60));
  const double scale = std::pow(10.0, rng.Uniform(-4.0, 4.0));
  Gradients g{Gaussian(d_a, batch, scale, rng), Gaussian(d_a, batch, scale, rng),
              Gaussian(d_a, batch, scale, rng)};
  g.hist.col(0).setZero();
  g.hist.col(1) = 3.0f * g.grad.col(1);
  g.hist.col(2) = -0.5f * g.grad.col(2);
  g.grad.col(3).setZero();
  return g;
}

TEST(MnemoFusion, GateMatchesReferenceColumnByColumn) {
  Rng rng(1);
  for (int rep = 0; rep < 50; ++rep) {
    const Gradients g = RandomGradients(rng);
    const double alpha = rng.Uniform(-20.0, 20.0);
    const double eps = rep % 5 == 0 ? 0.1 : 1e-8;
    VectorXf beta(g.grad.cols());
    AdaptiveGateBatch(g.hist, g.grad, alpha, eps, beta);
    for (Index b = 0; b < g.grad.cols(); ++b)
      EXPECT_TRUE(Close(beta(b), AdaptiveGate(g.hist.col(b).cast<double>(),
                                              g.grad.col(b).cast<double>(), alpha, eps)))
          << "column " << b;
    EXPECT_EQ(beta(0), 0.5f);  // empty memory: σ(0)
  }
}

TEST(MnemoFusion, BothFormsMatchReferenceWithGateAndFixedBeta) {
  Rng rng(2);
  for (FusionForm form : {FusionForm::kRecursive, FusionForm::kConvex})
    for (int rep = 0; rep < 40; ++rep) {
      const Gradients g = RandomGradients(rng);
      GradientFusionOptions o;
      o.form = form;
      o.alpha = rng.Uniform(-5.0, 5.0);
      if (rep % 3 == 1) o.beta = rng.Uniform01();
      if (rep % 3 == 2) o.beta = static_cast<double>(rng.Below(2));  // β ∈ {0, 1}
      const bool shared = rep % 2 == 0;  // one ∇_{t−1}^all for the whole batch
      const MatrixXf prev = shared ? MatrixXf(g.prev.col(0)) : g.prev;
      MatrixXf fused(g.grad.rows(), g.grad.cols());
      VectorXf beta(g.grad.cols());
      FuseGradientBatch(g.grad, g.hist, prev, o, fused, beta);
      for (Index b = 0; b < g.grad.cols(); ++b) {
        const FusedGradient ref =
            FuseGradient(g.grad.col(b).cast<double>(), g.hist.col(b).cast<double>(),
                         prev.col(shared ? 0 : b).cast<double>(), o);
        EXPECT_TRUE(Close(beta(b), ref.beta)) << ToString(form) << " column " << b;
        const double scale = std::max(ref.fused.cwiseAbs().maxCoeff(), 1e-30);
        for (Index r = 0; r < g.grad.rows(); ++r)  // relative to the column's scale
          EXPECT_TRUE(Close(fused(r, b) / scale, ref.fused(r) / scale))
              << ToString(form) << " column " << b;
      }
    }
}

TEST(MnemoFusion, PerturbedActionMatchesReferenceAndReturnsLambda) {
  Rng rng(3);
  for (int rep = 0; rep < 40; ++rep) {
    const auto d_a = static_cast<Index>(1 + rng.Below(6));
    const auto batch = static_cast<Index>(1 + rng.Below(50));
    const MatrixXf actions = Gaussian(d_a, batch, 1.0, rng);
    MatrixXf direction = Gaussian(d_a, batch, std::pow(10.0, rng.Uniform(-6.0, 4.0)), rng);
    direction.col(0).setZero();  // ∇^all = 0 leaves the action unchanged
    PerturbationSchedule schedule;
    schedule.lambda_min = rng.Uniform(0.0, 0.2);
    schedule.lambda_max = schedule.lambda_min + rng.Uniform(0.0, 0.5);
    schedule.t_max = 1000.0;
    const double t = rng.Uniform(0.0, 1000.0);
    MatrixXf perturbed(d_a, batch);
    const double lambda = PerturbActionBatch(actions, direction, t, schedule, perturbed);
    EXPECT_EQ(lambda, schedule.Lambda(t));
    for (Index b = 0; b < batch; ++b) {
      const PerturbedAction ref = PerturbAction(actions.col(b).cast<double>(),
                                                direction.col(b).cast<double>(), t, schedule);
      for (Index r = 0; r < d_a; ++r) EXPECT_TRUE(Close(perturbed(r, b), ref.action(r)));
    }
    EXPECT_EQ(perturbed.col(0), actions.col(0));
  }
}

// h(s) per form, pushed through random Jacobians and averaged, is the reference's ActorDirection.
TEST(MnemoFusion, ActorDirectionThroughJacobiansMatchesReference) {
  Rng rng(4);
  for (ActorUpdateForm form : {ActorUpdateForm::kPerturbedCritic, ActorUpdateForm::kChainRule,
                               ActorUpdateForm::kTargetRegression})
    for (int rep = 0; rep < 10; ++rep) {
      const auto d_a = static_cast<Index>(1 + rng.Below(4));
      const auto d_theta = static_cast<Index>(1 + rng.Below(12));
      const auto batch = static_cast<Index>(1 + rng.Below(16));
      const MatrixXf actions = Gaussian(d_a, batch, 1.0, rng);
      const MatrixXf fused = Gaussian(d_a, batch, 1.0, rng);
      const MatrixXf perturbed = Gaussian(d_a, batch, 1.0, rng);
      const MatrixXf critic = Gaussian(d_a, batch, 1.0, rng);  // ∇_a Q at a_pert, per column
      MatrixXf h(d_a, batch);
      ActorActionDirectionBatch(form, actions, fused, perturbed, critic, h);
      std::vector<ActorSample> samples(static_cast<std::size_t>(batch));
      VectorXd mine = VectorXd::Zero(d_theta);
      for (Index b = 0; b < batch; ++b) {
        ActorSample& s = samples[static_cast<std::size_t>(b)];
        s.jacobian = Gaussian(d_theta, d_a, 1.0, rng).cast<double>();
        s.action = actions.col(b).cast<double>();
        s.fused = fused.col(b).cast<double>();
        s.perturbed = perturbed.col(b).cast<double>();
        mine += s.jacobian * h.col(b).cast<double>() / static_cast<double>(batch);
      }
      const VectorXd ref =
          ActorDirection(form, samples, [&](std::size_t i, const VectorXd& a) -> VectorXd {
            EXPECT_EQ(a, samples[i].perturbed);  // the critic is asked at a_pert
            return critic.col(static_cast<Index>(i)).cast<double>();
          });
      for (Index p = 0; p < d_theta; ++p) EXPECT_TRUE(Close(mine(p), ref(p))) << ToString(form);
    }
}

TEST(MnemoFusion, AcrossBatchVarianceIsHalfTheMeanPairwiseSquaredDistance) {
  Rng rng(5);
  const MatrixXf x = Gaussian(3, 37, 2.0, rng);
  double pairwise = 0.0;  // (1/B²) Σ_{b,c} ‖x_b − x_c‖² = 2 (1/B) Σ_b ‖x_b − x̄‖²
  for (Index b = 0; b < x.cols(); ++b)
    for (Index c = 0; c < x.cols(); ++c)
      pairwise += (x.col(b).cast<double>() - x.col(c).cast<double>()).squaredNorm();
  pairwise /= static_cast<double>(x.cols() * x.cols());
  EXPECT_NEAR(AcrossBatchVariance(x), 0.5 * pairwise, 1e-9 * pairwise);
  EXPECT_EQ(AcrossBatchVariance(MatrixXf::Constant(3, 5, 1.5f)), 0.0);
}

TEST(MnemoFusion, BadInputsAreRefusedNamingTheField) {
  const MatrixXf g = MatrixXf::Ones(2, 3);
  MatrixXf out(2, 3);
  VectorXf beta(3);
  testing::ExpectThrowsNaming([&] { AdaptiveGateBatch(g, g, 1.0, 0.5, beta); }, "eps");
  testing::ExpectThrowsNaming([&] { AdaptiveGateBatch(MatrixXf::Ones(3, 3), g, 1.0, 1e-8, beta); },
                              "grad_hist rows");
  GradientFusionOptions o;
  o.beta = 1.5;
  testing::ExpectThrowsNaming([&] { FuseGradientBatch(g, g, g, o, out, beta); }, "beta");
  o = {};
  testing::ExpectThrowsNaming([&] { FuseGradientBatch(g, g, MatrixXf::Ones(2, 2), o, out, beta); },
                              "grad_all_prev cols");
  MatrixXf nan = g;
  nan(1, 2) = std::nanf("");
  testing::ExpectThrowsNaming([&] { FuseGradientBatch(nan, g, g, o, out, beta); }, "grad");
  PerturbationSchedule schedule;
  testing::ExpectThrowsNaming([&] { PerturbActionBatch(g, g, 2.0, schedule, out); }, "t");
  testing::ExpectThrowsNaming(
      [&] { ActorActionDirectionBatch(ActorUpdateForm::kChainRule, g, MatrixXf(), g, g, out); },
      "fused rows");
}

}  // namespace
}  // namespace mnemo::batched
