// Tests of the three actor-update forms (reference/actor_update.h) on a small tanh policy
// π_θ(s) = tanh(W s + b) with a quadratic critic, against central finite differences.
#include "reference/actor_update.h"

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
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;
using ::mnemo::testing::ExpectThrowsNaming;

// Fixed RapidCheck seed unless RC_PARAMS is set in the environment.
const bool kActorUpdateRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1033", /*overwrite=*/0) == 0;
}();

Eigen::MatrixXd DrawMatrix(int rows, int cols, double lo, double hi) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = *DoubleInRange(lo, hi);
  return m;
}

Eigen::MatrixXd NormalMatrix(int rows, int cols, Rng& rng) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.Normal();
  return m;
}

// π_θ(s) = tanh(W s + b), θ = (W row-major, b), d_θ = d_a d_s + d_a.
struct TanhPolicy {
  int d_s;
  int d_a;
  int d_theta() const { return d_a * d_s + d_a; }

  Eigen::VectorXd Act(const Eigen::VectorXd& theta, const Eigen::VectorXd& s) const {
    Eigen::VectorXd a(d_a);
    for (int j = 0; j < d_a; ++j) {
      double z = theta[d_a * d_s + j];
      for (int k = 0; k < d_s; ++k) z += theta[j * d_s + k] * s[k];
      a[j] = std::tanh(z);
    }
    return a;
  }

  // J_π(s) = ∇_θ π_θ(s), d_θ × d_a: J(p, j) = ∂π_j / ∂θ_p.
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& theta, const Eigen::VectorXd& s) const {
    const Eigen::VectorXd a = Act(theta, s);
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(d_theta(), d_a);
    for (int j = 0; j < d_a; ++j) {
      const double slope = 1.0 - a[j] * a[j];
      for (int k = 0; k < d_s; ++k) jac(j * d_s + k, j) = slope * s[k];
      jac(d_a * d_s + j, j) = slope;
    }
    return jac;
  }
};

// Q(s, a) = −½ (a − M s)ᵀ A (a − M s) + cᵀ a with A symmetric positive definite.
struct QuadraticCritic {
  Eigen::MatrixXd A;
  Eigen::MatrixXd M;
  Eigen::VectorXd c;

  double Value(const Eigen::VectorXd& s, const Eigen::VectorXd& a) const {
    const Eigen::VectorXd r = a - M * s;
    return -0.5 * r.dot(A * r) + c.dot(a);
  }
  Eigen::VectorXd ActionGradient(const Eigen::VectorXd& s, const Eigen::VectorXd& a) const {
    return -A * (a - M * s) + c;
  }
};

// Central finite-difference gradient of f at theta.
Eigen::VectorXd ActorUpdateFiniteDifferenceGradient(
    const std::function<double(const Eigen::VectorXd&)>& f,
    const Eigen::VectorXd& theta,
    double step = 1e-5) {
  Eigen::VectorXd g(theta.size());
  for (Eigen::Index p = 0; p < theta.size(); ++p) {
    Eigen::VectorXd plus = theta;
    Eigen::VectorXd minus = theta;
    plus[p] += step;
    minus[p] -= step;
    g[p] = (f(plus) - f(minus)) / (2.0 * step);
  }
  return g;
}

// A fixed problem: d_s = 3, d_a = 2, d_θ = 8, a batch of 5 states, a critic with a coupled A.
class ActorUpdateProblem : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(77);
    theta_ = 0.5 * NormalMatrix(policy_.d_theta(), 1, rng).col(0);
    for (int i = 0; i < 5; ++i) states_.push_back(NormalMatrix(policy_.d_s, 1, rng).col(0));
    const Eigen::MatrixXd B = NormalMatrix(policy_.d_a, policy_.d_a, rng);
    critic_.A = B * B.transpose() + Eigen::MatrixXd::Identity(policy_.d_a, policy_.d_a);
    critic_.M = 0.4 * NormalMatrix(policy_.d_a, policy_.d_s, rng);
    critic_.c = NormalMatrix(policy_.d_a, 1, rng).col(0);
    schedule_.lambda_min = 0.05;
    schedule_.lambda_max = 0.3;
    schedule_.t_max = 100.0;
    // Fused directions from eq. 9 with a retrieved direction that partly disagrees with ∇_t.
    for (int i = 0; i < 5; ++i) {
      const Eigen::VectorXd a = policy_.Act(theta_, states_[i]);
      const Eigen::VectorXd grad = critic_.ActionGradient(states_[i], a);
      const Eigen::VectorXd hist = NormalMatrix(policy_.d_a, 1, rng).col(0);
      const Eigen::VectorXd prev = NormalMatrix(policy_.d_a, 1, rng).col(0);
      GradientFusionOptions options;
      options.alpha = 2.0;
      const Eigen::VectorXd fused = FuseGradient(grad, hist, prev, options).fused;
      ActorSample sample;
      sample.jacobian = policy_.Jacobian(theta_, states_[i]);
      sample.action = a;
      sample.fused = fused;
      sample.perturbed = PerturbAction(a, fused, 40.0, schedule_).action;
      batch_.push_back(sample);
      grads_.push_back(grad);
    }
  }

  double Tolerance(const Eigen::VectorXd& reference) const {
    // Central differences with step 1e-5 on O(1) smooth functions: truncation O(1e-10),
    // cancellation O(1e-11).
    return 1e-8 * (1.0 + reference.norm());
  }

  TanhPolicy policy_{3, 2};
  Eigen::VectorXd theta_;
  std::vector<Eigen::VectorXd> states_;
  QuadraticCritic critic_;
  PerturbationSchedule schedule_;
  std::vector<ActorSample> batch_;
  std::vector<Eigen::VectorXd> grads_;  // ∇_t = ∇_a Q(s, π_θ(s)) per sample
};

TEST_F(ActorUpdateProblem, JacobianConventionIsThetaByAction) {
  // The test policy's Jacobian against finite differences, column j = ∇_θ π_j.
  for (const Eigen::VectorXd& s : states_) {
    const Eigen::MatrixXd jac = policy_.Jacobian(theta_, s);
    ASSERT_EQ(jac.rows(), policy_.d_theta());
    ASSERT_EQ(jac.cols(), policy_.d_a);
    for (int j = 0; j < policy_.d_a; ++j) {
      const Eigen::VectorXd fd = ActorUpdateFiniteDifferenceGradient(
          [&](const Eigen::VectorXd& th) { return policy_.Act(th, s)[j]; }, theta_);
      EXPECT_LE((jac.col(j) - fd).norm(), 1e-9);
    }
  }
}

TEST_F(ActorUpdateProblem, ChainRuleMatchesFiniteDifference) {
  // With ∇^all = ∇_t the chain-rule form is the deterministic policy gradient
  // ∇_θ mean_s Q(s, π_θ(s)) (eq. 35).
  std::vector<ActorSample> batch = batch_;
  for (std::size_t i = 0; i < batch.size(); ++i) batch[i].fused = grads_[i];
  const Eigen::VectorXd direction = ActorDirection(ActorUpdateForm::kChainRule, batch);
  const Eigen::VectorXd fd = ActorUpdateFiniteDifferenceGradient(
      [&](const Eigen::VectorXd& th) {
        double sum = 0.0;
        for (const auto& s : states_) sum += critic_.Value(s, policy_.Act(th, s));
        return sum / static_cast<double>(states_.size());
      },
      theta_);
  ASSERT_EQ(direction.size(), policy_.d_theta());
  EXPECT_LE((direction - fd).norm(), Tolerance(fd)) << direction.transpose() << "\n"
                                                    << fd.transpose();
}

TEST_F(ActorUpdateProblem, ChainRuleIsGradientOfLinearisedObjective) {
  // g̃ = ∇_θ mean_s ⟨π_θ(s), ∇^all(s)⟩ with ∇^all held fixed (eq. 46).
  const Eigen::VectorXd direction = ActorDirection(ActorUpdateForm::kChainRule, batch_);
  const Eigen::VectorXd fd = ActorUpdateFiniteDifferenceGradient(
      [&](const Eigen::VectorXd& th) {
        double sum = 0.0;
        for (std::size_t i = 0; i < states_.size(); ++i)
          sum += policy_.Act(th, states_[i]).dot(batch_[i].fused);
        return sum / static_cast<double>(states_.size());
      },
      theta_);
  EXPECT_LE((direction - fd).norm(), Tolerance(fd));
}

TEST_F(ActorUpdateProblem, TargetRegressionEqualsGradientOfHalfSquaredDistance) {
  // g̃ = −∇_θ mean_s ½‖π_θ(s) − a_pert(s)‖² with a_pert held fixed.
  const Eigen::VectorXd direction = ActorDirection(ActorUpdateForm::kTargetRegression, batch_);
  const Eigen::VectorXd fd = ActorUpdateFiniteDifferenceGradient(
      [&](const Eigen::VectorXd& th) {
        double sum = 0.0;
        for (std::size_t i = 0; i < states_.size(); ++i)
          sum += 0.5 * (policy_.Act(th, states_[i]) - batch_[i].perturbed).squaredNorm();
        return sum / static_cast<double>(states_.size());
      },
      theta_);
  EXPECT_LE((direction + fd).norm(), Tolerance(fd));
  // A small step along it reduces the regression loss.
  const auto loss = [&](const Eigen::VectorXd& th) {
    double sum = 0.0;
    for (std::size_t i = 0; i < states_.size(); ++i)
      sum += 0.5 * (policy_.Act(th, states_[i]) - batch_[i].perturbed).squaredNorm();
    return sum;
  };
  EXPECT_LT(loss(ActorStep(theta_, 1e-2, direction)), loss(theta_));
}

TEST_F(ActorUpdateProblem, TargetRegressionIsChainRuleOnNormalisedStep) {
  // a_pert − π = λ_t ∇^all / (‖∇^all‖ + ε) (eq. 11), so the two forms coincide after
  // substituting the normalised step for ∇^all.
  std::vector<ActorSample> normalised = batch_;
  const double lambda = schedule_.Lambda(40.0);
  for (auto& sample : normalised)
    sample.fused = lambda * sample.fused / (sample.fused.norm() + schedule_.eps);
  const Eigen::VectorXd target = ActorDirection(ActorUpdateForm::kTargetRegression, batch_);
  const Eigen::VectorXd chain = ActorDirection(ActorUpdateForm::kChainRule, normalised);
  EXPECT_LE((target - chain).norm(), 1e-14 * (1.0 + chain.norm()));
}

TEST_F(ActorUpdateProblem, PerturbedCriticMatchesFiniteDifferenceAtPerturbedAction) {
  // Eq. 12: J_π(s) ∇_a Q(s, a_pert) = ∇_θ Q(s, π_θ(s) + δ(s)) with δ = a_pert − π_θt(s) fixed.
  std::vector<std::size_t> seen;
  const ActionGradientFn critic = [&](std::size_t i, const Eigen::VectorXd& a) {
    seen.push_back(i);
    EXPECT_EQ(a, batch_[i].perturbed);
    return critic_.ActionGradient(states_[i], a);
  };
  const Eigen::VectorXd direction =
      ActorDirection(ActorUpdateForm::kPerturbedCritic, batch_, critic);
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  const Eigen::VectorXd fd = ActorUpdateFiniteDifferenceGradient(
      [&](const Eigen::VectorXd& th) {
        double sum = 0.0;
        for (std::size_t i = 0; i < states_.size(); ++i) {
          const Eigen::VectorXd delta = batch_[i].perturbed - batch_[i].action;
          sum += critic_.Value(states_[i], policy_.Act(th, states_[i]) + delta);
        }
        return sum / static_cast<double>(states_.size());
      },
      theta_);
  EXPECT_LE((direction - fd).norm(), Tolerance(fd));
}

TEST_F(ActorUpdateProblem, PerturbedCriticEqualsChainRuleForLinearCriticGradient) {
  // Q(s, a) = c(s)ᵀ a: ∇_a Q ≡ c(s) does not depend on a, so ∇_a Q(s, a_pert) = ∇_t and eq. 12
  // equals the chain rule exactly when ∇^all = ∇_t (β = 0 in eq. 9).
  std::vector<Eigen::VectorXd> slopes;
  Rng rng(5);
  for (std::size_t i = 0; i < batch_.size(); ++i)
    slopes.push_back(NormalMatrix(policy_.d_a, 1, rng).col(0));
  const ActionGradientFn linear = [&](std::size_t i, const Eigen::VectorXd&) { return slopes[i]; };
  std::vector<ActorSample> batch = batch_;
  GradientFusionOptions no_memory;
  no_memory.beta = 0.0;
  for (std::size_t i = 0; i < batch.size(); ++i)
    batch[i].fused = FuseGradient(slopes[i], batch[i].fused, batch[i].fused, no_memory).fused;
  const Eigen::VectorXd perturbed =
      ActorDirection(ActorUpdateForm::kPerturbedCritic, batch, linear);
  const Eigen::VectorXd chain = ActorDirection(ActorUpdateForm::kChainRule, batch);
  EXPECT_LE((perturbed - chain).norm(), 1e-15 * (1.0 + chain.norm()));

  // For the same linear critic eq. 12 does not see ∇^all at all (a_pert changes, ∇_a Q does not),
  // whereas the chain rule does.
  std::vector<ActorSample> moved = batch;
  for (auto& sample : moved) {
    sample.fused = -3.0 * sample.fused + Eigen::VectorXd::Ones(policy_.d_a);
    sample.perturbed = PerturbAction(sample.action, sample.fused, 90.0, schedule_).action;
  }
  EXPECT_EQ(ActorDirection(ActorUpdateForm::kPerturbedCritic, moved, linear), perturbed);
  EXPECT_GT((ActorDirection(ActorUpdateForm::kChainRule, moved) - chain).norm(), 0.1);
}

TEST_F(ActorUpdateProblem, PerturbedCriticSubtractsStepForUnitCurvatureCritic) {
  // With A = I, ∇_a Q(s, a + δ) = ∇_a Q(s, a) − δ exactly, so
  //   eq. 12 = chain rule on ∇_t − target regression:
  // the memory-informed step enters eq. 12 with a minus sign.
  QuadraticCritic unit = critic_;
  unit.A = Eigen::MatrixXd::Identity(policy_.d_a, policy_.d_a);
  std::vector<ActorSample> instant = batch_;
  for (std::size_t i = 0; i < instant.size(); ++i)
    instant[i].fused = unit.ActionGradient(states_[i], batch_[i].action);
  const ActionGradientFn critic = [&](std::size_t i, const Eigen::VectorXd& a) {
    return unit.ActionGradient(states_[i], a);
  };
  const Eigen::VectorXd perturbed =
      ActorDirection(ActorUpdateForm::kPerturbedCritic, batch_, critic);
  const Eigen::VectorXd expected = ActorDirection(ActorUpdateForm::kChainRule, instant) -
                                   ActorDirection(ActorUpdateForm::kTargetRegression, batch_);
  EXPECT_LE((perturbed - expected).norm(), 1e-14 * (1.0 + expected.norm()));
}

TEST_F(ActorUpdateProblem, DirectionIsBatchMean) {
  for (ActorUpdateForm form : {ActorUpdateForm::kPerturbedCritic, ActorUpdateForm::kChainRule,
                               ActorUpdateForm::kTargetRegression}) {
    const ActionGradientFn critic = [&](std::size_t i, const Eigen::VectorXd& a) {
      return critic_.ActionGradient(states_[i], a);
    };
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(policy_.d_theta());
    for (std::size_t i = 0; i < batch_.size(); ++i) {
      const ActionGradientFn single = [&, i](std::size_t, const Eigen::VectorXd& a) {
        return critic_.ActionGradient(states_[i], a);
      };
      mean += ActorDirection(form, {batch_[i]}, single);
    }
    mean /= static_cast<double>(batch_.size());
    EXPECT_LE((ActorDirection(form, batch_, critic) - mean).norm(), 1e-14 * (1.0 + mean.norm()))
        << ToString(form);
  }
}

RC_GTEST_PROP(ActorUpdate, ChainRuleIsLinearInFusedDirection, ()) {
  const int d_theta = *rc::gen::inRange(1, 7);
  const int d_a = *rc::gen::inRange(1, 4);
  const int n = *rc::gen::inRange(1, 4);
  const double x = *DoubleInRange(-3.0, 3.0);
  const double y = *DoubleInRange(-3.0, 3.0);
  std::vector<ActorSample> b1;
  std::vector<ActorSample> b2;
  std::vector<ActorSample> mix;
  for (int i = 0; i < n; ++i) {
    ActorSample s1;
    s1.jacobian = DrawMatrix(d_theta, d_a, -2.0, 2.0);
    s1.fused = DrawMatrix(d_a, 1, -2.0, 2.0).col(0);
    ActorSample s2 = s1;
    s2.fused = DrawMatrix(d_a, 1, -2.0, 2.0).col(0);
    ActorSample sm = s1;
    sm.fused = x * s1.fused + y * s2.fused;
    b1.push_back(s1);
    b2.push_back(s2);
    mix.push_back(sm);
  }
  const Eigen::VectorXd lhs = ActorDirection(ActorUpdateForm::kChainRule, mix);
  const Eigen::VectorXd rhs = x * ActorDirection(ActorUpdateForm::kChainRule, b1) +
                              y * ActorDirection(ActorUpdateForm::kChainRule, b2);
  RC_ASSERT(lhs.size() == d_theta);
  RC_ASSERT((lhs - rhs).norm() <= 1e-13 * (1.0 + rhs.norm()));
}

TEST(ActorUpdate, ActorStepAddsScaledDirection) {
  Eigen::VectorXd theta(3);
  theta << 1.0, -2.0, 0.5;
  Eigen::VectorXd direction(3);
  direction << 0.25, 0.5, -1.0;
  const Eigen::VectorXd next = ActorStep(theta, 0.1, direction);
  EXPECT_LE((next - (theta + 0.1 * direction)).norm(), 0.0);
  EXPECT_EQ(ActorStep(theta, 0.0, direction), theta);
}

TEST(ActorUpdate, FormNamesRoundTrip) {
  for (ActorUpdateForm form : {ActorUpdateForm::kPerturbedCritic, ActorUpdateForm::kChainRule,
                               ActorUpdateForm::kTargetRegression})
    EXPECT_EQ(ParseActorUpdateForm(ToString(form)), form);
  EXPECT_STREQ(ToString(ActorUpdateForm::kChainRule), "chain_rule");
  ExpectThrowsNaming([] { ParseActorUpdateForm("eq12"); }, "form");
  ExpectThrowsNaming([] { ParseActorUpdateForm("", "actor.form"); }, "actor.form");
}

TEST(ActorUpdate, BadInputThrowsNamingField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ActorSample good;
  good.jacobian = Eigen::MatrixXd::Ones(3, 2);
  good.action = Eigen::VectorXd::Zero(2);
  good.fused = Eigen::VectorXd::Ones(2);
  good.perturbed = Eigen::VectorXd::Constant(2, 0.1);
  const ActionGradientFn critic = [](std::size_t, const Eigen::VectorXd& a) { return a; };
  const auto all_forms = {ActorUpdateForm::kPerturbedCritic, ActorUpdateForm::kChainRule,
                          ActorUpdateForm::kTargetRegression};
  for (ActorUpdateForm form : all_forms) {
    EXPECT_NO_THROW(ActorDirection(form, {good, good}, critic)) << ToString(form);
    ExpectThrowsNaming([&] { ActorDirection(form, {}, critic); }, "batch");
    ActorSample bad = good;
    bad.jacobian = Eigen::MatrixXd::Ones(4, 2);
    ExpectThrowsNaming(
        [&] {
          ActorDirection(form, {good, bad}, critic);
        },
        "batch[1].jacobian rows");
    bad.jacobian = Eigen::MatrixXd::Ones(3, 3);
    ExpectThrowsNaming(
        [&] {
          ActorDirection(form, {good, bad}, critic);
        },
        "batch[1].jacobian cols");
    bad.jacobian = good.jacobian;
    bad.jacobian(2, 1) = nan;
    ExpectThrowsNaming([&] { ActorDirection(form, {bad}, critic); }, "batch[0].jacobian");
    bad.jacobian = Eigen::MatrixXd(0, 2);
    ExpectThrowsNaming([&] { ActorDirection(form, {bad}, critic); },
                       "batch[0].jacobian rows (d_theta)");
  }
  // Each form validates the members it reads, and only those.
  ActorSample no_fused = good;
  no_fused.fused = Eigen::VectorXd();
  ExpectThrowsNaming(
      [&] {
        ActorDirection(ActorUpdateForm::kChainRule, {good, no_fused});
      },
      "batch[1].fused");
  EXPECT_NO_THROW(ActorDirection(ActorUpdateForm::kTargetRegression, {no_fused}));
  ActorSample inf_fused = good;
  inf_fused.fused[0] = inf;
  ExpectThrowsNaming([&] { ActorDirection(ActorUpdateForm::kChainRule, {inf_fused}); },
                     "batch[0].fused");
  ActorSample bad_pert = good;
  bad_pert.perturbed = Eigen::VectorXd::Zero(3);
  ExpectThrowsNaming([&] { ActorDirection(ActorUpdateForm::kTargetRegression, {bad_pert}); },
                     "batch[0].perturbed");
  ExpectThrowsNaming([&] { ActorDirection(ActorUpdateForm::kPerturbedCritic, {bad_pert}, critic); },
                     "batch[0].perturbed");
  EXPECT_NO_THROW(ActorDirection(ActorUpdateForm::kChainRule, {bad_pert}));
  ActorSample bad_action = good;
  bad_action.action[1] = nan;
  ExpectThrowsNaming([&] { ActorDirection(ActorUpdateForm::kTargetRegression, {bad_action}); },
                     "batch[0].action");
  // The critic is required by eq. 12, and its output is checked.
  ExpectThrowsNaming([&] { ActorDirection(ActorUpdateForm::kPerturbedCritic, {good}); },
                     "critic_action_gradient");
  const ActionGradientFn wrong_size = [](std::size_t, const Eigen::VectorXd&) {
    return Eigen::VectorXd(Eigen::VectorXd::Zero(5));
  };
  ExpectThrowsNaming(
      [&] {
        ActorDirection(ActorUpdateForm::kPerturbedCritic, {good, good}, wrong_size);
      },
      "critic_action_gradient(batch[0])");
  const ActionGradientFn non_finite = [&](std::size_t i, const Eigen::VectorXd& a) {
    return i == 1 ? Eigen::VectorXd(Eigen::VectorXd::Constant(2, nan)) : a;
  };
  ExpectThrowsNaming(
      [&] {
        ActorDirection(ActorUpdateForm::kPerturbedCritic, {good, good}, non_finite);
      },
      "critic_action_gradient(batch[1])");
  ExpectThrowsNaming([&] { ActorDirection(static_cast<ActorUpdateForm>(9), {good}); }, "form");
  // ActorStep.
  const Eigen::VectorXd theta = Eigen::VectorXd::Ones(3);
  ExpectThrowsNaming([&] { ActorStep(theta, 0.1, Eigen::VectorXd::Ones(2)); }, "direction");
  ExpectThrowsNaming([&] { ActorStep(theta, 0.1, Eigen::VectorXd::Constant(3, inf)); },
                     "direction");
  ExpectThrowsNaming([&] { ActorStep(Eigen::VectorXd::Constant(3, nan), 0.1, theta); }, "theta");
  ExpectThrowsNaming([&] { ActorStep(Eigen::VectorXd(), 0.1, Eigen::VectorXd()); }, "theta");
  for (double eta : {-0.1, nan, inf})
    ExpectThrowsNaming([&] { ActorStep(theta, eta, theta); }, "eta");
}

}  // namespace
}  // namespace mnemo
