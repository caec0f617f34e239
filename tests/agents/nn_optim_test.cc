// agents/nn/adam and param_ops: Adam against the update formula worked by hand on tiny inputs,
// global gradient-norm clipping, Polyak averaging, and the options' validation.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "agents/nn/adam.h"
#include "agents/nn/init.h"
#include "agents/nn/param_ops.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::nn {
namespace {

// torch.optim.Adam's update for one scalar, in double: returns θ after the steps with gradients gs.
double AdamByHand(
    double theta, const std::vector<double>& gs, double lr, double b1, double b2, double eps) {
  double m = 0.0, v = 0.0;
  for (std::size_t i = 0; i < gs.size(); ++i) {
    const double t = static_cast<double>(i + 1);
    m = b1 * m + (1 - b1) * gs[i];
    v = b2 * v + (1 - b2) * gs[i] * gs[i];
    const double m_hat = m / (1 - std::pow(b1, t));  // bias-corrected moments
    const double v_hat_sqrt = std::sqrt(v) / std::sqrt(1 - std::pow(b2, t));
    theta -= lr * m_hat / (v_hat_sqrt + eps);
  }
  return theta;
}

TEST(Adam, FirstStepWorkedByHand) {
  // t = 1, g = 0.5, lr = 0.1: m = 0.05, v = 0.00025, m̂ = 0.5, √v̂ = 0.5, so
  // θ₁ = θ₀ − 0.1 · 0.5 / (0.5 + 1e-8) = 1 − 0.1 (to float precision).
  Adam adam(1, AdamOptions{.learning_rate = 0.1});
  Eigen::VectorXf theta = Eigen::VectorXf::Constant(1, 1.0f);
  Eigen::VectorXf g = Eigen::VectorXf::Constant(1, 0.5f);
  adam.Step(theta, g);
  EXPECT_FLOAT_EQ(theta(0), 0.9f);
  EXPECT_FLOAT_EQ(adam.exp_avg()(0), 0.05f);
  EXPECT_FLOAT_EQ(adam.exp_avg_sq()(0), 0.00025f);
  EXPECT_EQ(adam.step_count(), 1);
}

TEST(Adam, SeveralStepsMatchTheFormulaWithDefaultAndCustomHyperparameters) {
  const std::vector<double> gs = {0.5, -1.0, 0.25, 2.0, -0.125};
  for (const AdamOptions& o :
       {AdamOptions{}, AdamOptions{.learning_rate = 0.03, .beta1 = 0.5, .beta2 = 0.75, .eps = 0.1},
        AdamOptions{.learning_rate = 3e-4, .beta1 = 0.0, .beta2 = 0.9, .eps = 1e-6}}) {
    Adam adam(3, o);
    Eigen::VectorXf theta(3);
    theta << 1.0f, -2.0f, 0.0f;
    const Eigen::VectorXf theta0 = theta;
    const float scale[3] = {1.0f, -3.0f, 1e-3f};  // per coordinate: g_i = scale_i · gs[t]
    for (double g : gs) {
      Eigen::VectorXf grad(3);
      for (int i = 0; i < 3; ++i) grad(i) = static_cast<float>(scale[i] * g);
      adam.Step(theta, grad);
    }
    for (int i = 0; i < 3; ++i) {
      std::vector<double> gi;
      for (double g : gs) gi.push_back(static_cast<double>(static_cast<float>(scale[i] * g)));
      const double expected = AdamByHand(theta0(i), gi, o.learning_rate, o.beta1, o.beta2, o.eps);
      EXPECT_NEAR(theta(i), expected, 2e-6 * (1.0 + std::abs(expected)))
          << "coordinate " << i << " lr " << o.learning_rate;
    }
  }
}

TEST(Adam, FirstStepMovesEveryCoordinateByLearningRateAgainstTheGradientSign) {
  // With m̂ = g and √v̂ = |g| after one step, Δθ = −lr g/(|g| + ε) (≈ −lr sign g for |g| ≫ ε).
  Rng rng(3);
  const int n = 1000;
  Adam adam(n, AdamOptions{.learning_rate = 0.01});
  Eigen::VectorXf theta = Eigen::VectorXf::Zero(n), g(n);
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform(-1, 1);
    g(i) = static_cast<float>(u > 0 ? u + 1e-3 : u - 1e-3);
  }
  adam.Step(theta, g);
  // Float rounding of a step of size 0.01 (ulp ≈ 1e-9) over a few operations: 1e-8.
  for (int i = 0; i < n; ++i) {
    const double gi = g(i);
    EXPECT_NEAR(theta(i), -0.01 * gi / (std::abs(gi) + 1e-8), 1e-8) << i;
    EXPECT_NEAR(theta(i), gi > 0 ? -0.01 : 0.01, 1e-7) << i;  // |g| >= 1e-3: ε/|g| <= 1e-5
  }
}

TEST(Adam, StepOnANetworkAndLearningRateSchedule) {
  MlpOptions o;
  o.input_dim = 2;
  o.hidden = {3};
  o.output_dim = 1;
  Mlp net(o);
  net.grads().setConstant(1.0f);
  Adam adam(net, AdamOptions{.learning_rate = 0.5});
  adam.Step(net);
  EXPECT_TRUE(net.params().isApprox(Eigen::VectorXf::Constant(net.num_params(), -0.5f), 1e-6f));
  adam.set_learning_rate(0.25);
  EXPECT_EQ(adam.options().learning_rate, 0.25);
  EXPECT_THROW(adam.set_learning_rate(0.0), InvalidArgument);
}

template <typename F>
void ExpectOptimInvalid(F&& call, const std::string& field, const std::string& value) {
  try {
    call();
    ADD_FAILURE() << "no throw; expected field " << field;
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(field + ":", 0), 0u) << what;
    EXPECT_NE(what.find(value), std::string::npos) << what;
  }
}

// torch.optim.Adam computes √v with a correctly rounded square root; so does Adam::Step, on every
// ISA level (elementwise.h): each float of the step equals the scalar formula with std::sqrt, bit
// for bit. (Eigen 3.4's vectorised float sqrt() is an rsqrt approximation: 39% of its results
// differ in the last bit, which is how an earlier Adam drifted from torch.)
TEST(Adam, StepIsTheScalarFormulaWithACorrectlyRoundedSqrtBitForBit) {
  constexpr int n = 1003;  // not a multiple of any vector width: the tail runs too
  Rng rng(91);
  Eigen::VectorXf theta(n), g(n);
  for (int i = 0; i < n; ++i) {
    theta[i] = static_cast<float>(rng.Normal());
    g[i] = static_cast<float>(std::ldexp(rng.Normal(), static_cast<int>(rng.Below(30)) - 15));
  }
  const AdamOptions o{3e-4, 0.9, 0.999, 1e-8};
  Adam adam(n, o);
  Eigen::VectorXf expected = theta, m = Eigen::VectorXf::Zero(n), v = Eigen::VectorXf::Zero(n);
  for (int t = 1; t <= 3; ++t) {
    adam.Step(theta, g);
    const float neg_step = static_cast<float>(-(o.learning_rate / (1.0 - std::pow(o.beta1, t))));
    const float c2_sqrt = static_cast<float>(std::sqrt(1.0 - std::pow(o.beta2, t)));
    for (int i = 0; i < n; ++i) {
      m[i] = m[i] * 0.9f + static_cast<float>(1.0 - 0.9) * g[i];
      v[i] = v[i] * 0.999f + (static_cast<float>(1.0 - 0.999) * g[i]) * g[i];
      expected[i] += (neg_step * m[i]) / (std::sqrt(v[i]) / c2_sqrt + 1e-8f);
    }
    for (int i = 0; i < n; ++i) ASSERT_EQ(theta[i], expected[i]) << "step " << t << ", i " << i;
    for (int i = 0; i < n; ++i) g[i] = -0.5f * g[i] + 0.01f;
  }
}

// Advance + Apply on ranges (the two-thread TD3 step) is Step, bit for bit.
TEST(Adam, ApplyOnRangesIsStepBitForBit) {
  constexpr int n = 1003;
  Rng rng(92);
  Eigen::VectorXf theta(n), g(n);
  for (int i = 0; i < n; ++i) {
    theta[i] = static_cast<float>(rng.Normal());
    g[i] = static_cast<float>(rng.Normal());
  }
  Eigen::VectorXf split = theta;
  Adam whole(n, {1e-3, 0.8, 0.99, 1e-7}), parts(n, {1e-3, 0.8, 0.99, 1e-7});
  for (int t = 1; t <= 3; ++t) {
    whole.Step(theta, g);
    const Adam::StepScalars k = parts.Advance();
    const Eigen::Index cut = 17 * t + 500;  // off any vector boundary
    parts.Apply(k, split, g, cut, n);
    parts.Apply(k, split, g, 0, cut);
    EXPECT_EQ(parts.step_count(), whole.step_count());
    for (int i = 0; i < n; ++i) ASSERT_EQ(split[i], theta[i]) << "step " << t << ", i " << i;
    for (int i = 0; i < n; ++i) ASSERT_EQ(parts.exp_avg_sq()[i], whole.exp_avg_sq()[i]);
    g = -0.5f * g.array() + 0.01f;
  }
}

TEST(Adam, BadOptionsThrowNamingTheField) {
  ExpectOptimInvalid([] { AdamOptions{.learning_rate = -1}.Validate(); }, "adam.learning_rate",
                     "-1");
  ExpectOptimInvalid([] { AdamOptions{.beta1 = 1.0}.Validate("actor_adam"); }, "actor_adam.beta1",
                     "got 1");
  ExpectOptimInvalid([] { AdamOptions{.beta2 = -0.1}.Validate(); }, "adam.beta2", "-0.1");
  ExpectOptimInvalid([] { AdamOptions{.eps = -1e-8}.Validate(); }, "adam.eps", "e-08");
  ExpectOptimInvalid([] { Adam(4, AdamOptions{.beta1 = std::nan("")}); }, "adam.beta1", "nan");
}

TEST(ClipGradNorm, ScalesToMaxNormOnlyWhenAbove) {
  Eigen::VectorXf g(2);
  g << 3.0f, 4.0f;  // ‖g‖ = 5
  EXPECT_DOUBLE_EQ(ClipGradNorm(g, 10.0), 5.0);
  EXPECT_EQ(g(0), 3.0f);  // untouched below max_norm
  EXPECT_EQ(g(1), 4.0f);
  EXPECT_DOUBLE_EQ(ClipGradNorm(g, 1.0), 5.0);  // returns the norm before clipping
  const double c = 1.0 / (5.0 + 1e-6);          // max_norm / (‖g‖ + 1e-6)
  EXPECT_FLOAT_EQ(g(0), static_cast<float>(3.0 * c));
  EXPECT_FLOAT_EQ(g(1), static_cast<float>(4.0 * c));
  EXPECT_NEAR(g.norm(), 1.0, 1e-6);
  ExpectOptimInvalid([&] { ClipGradNorm(g, 0.0); }, "clip.max_norm", "got 0");
}

TEST(ClipGradNorm, OneNormAcrossSeveralNetworks) {
  MlpOptions o;
  o.input_dim = 1;
  o.hidden = {};
  o.output_dim = 1;  // two parameters: w, b
  Mlp a(o), b(o);
  a.grads() << 1.0f, 2.0f;
  b.grads() << 2.0f, 4.0f;  // total ‖g‖ = √(1 + 4 + 4 + 16) = 5
  EXPECT_DOUBLE_EQ(ClipGradNorm({&a, &b}, 2.5), 5.0);
  const float c = static_cast<float>(2.5 / (5.0 + 1e-6));
  EXPECT_FLOAT_EQ(a.grads()(1), 2.0f * c);
  EXPECT_FLOAT_EQ(b.grads()(0), 2.0f * c);
  const double total = std::sqrt(a.grads().squaredNorm() + b.grads().squaredNorm());
  EXPECT_NEAR(total, 2.5, 1e-5);
}

TEST(Polyak, BlendsTargetTowardsOnline) {
  MlpOptions o;
  o.input_dim = 3;
  o.hidden = {4};
  o.output_dim = 2;
  Mlp online(o), target(o);
  Rng rng(2);
  InitPyTorchDefault(online, rng);
  InitPyTorchDefault(target, rng);
  const Eigen::VectorXf t0 = target.params();
  PolyakUpdate(online, target, 0.0);  // τ = 0: unchanged
  EXPECT_TRUE((target.params().array() == t0.array()).all());
  PolyakUpdate(online, target, 0.25);  // θ' = τ θ + (1 − τ) θ'
  for (Eigen::Index i = 0; i < t0.size(); ++i)
    EXPECT_FLOAT_EQ(target.params()(i), 0.25f * online.params()(i) + 0.75f * t0(i));
  PolyakUpdate(online, target, 1.0);  // τ = 1: a copy
  EXPECT_TRUE((target.params().array() == online.params().array()).all());
  ExpectOptimInvalid([&] { PolyakUpdate(online, target, 1.5); }, "polyak.tau", "1.5");
  MlpOptions other = o;
  other.output_dim = 1;
  Mlp wrong(other);
  ExpectOptimInvalid([&] { PolyakUpdate(online, wrong, 0.5); }, "polyak.target.output_dim", "2");
}

}  // namespace
}  // namespace mnemo::nn
