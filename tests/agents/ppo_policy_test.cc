// agents/ppo/diag_gaussian_policy and categorical_policy: the batched log-probabilities and
// entropies against their closed forms, their gradients against central differences of an
// independent double-precision implementation, and sampling against the distribution's moments.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "agents/ppo/categorical_policy.h"
#include "agents/ppo/diag_gaussian_policy.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::agents {
namespace {

Eigen::MatrixXf RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng, double scale = 1.0) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    m.data()[i] = static_cast<float>(scale * rng.Normal());
  return m;
}

// L(μ, ℓ) = Σ_i w_i log N(a_i; μ_i, diag e^{2ℓ}) + Σ_i e_i H, written from the density
// p(a) = Π_j exp(−((a_j − μ_j)/σ_j)²/2) / (σ_j √(2π)) in double.
double GaussianObjective(const Eigen::MatrixXd& mean,
                         const Eigen::VectorXd& log_std,
                         const Eigen::MatrixXd& actions,
                         const Eigen::RowVectorXd& w,
                         const Eigen::RowVectorXd& e) {
  double total = 0.0;
  for (Eigen::Index i = 0; i < mean.cols(); ++i) {
    double density = 1.0;
    double entropy = 0.0;
    for (Eigen::Index j = 0; j < mean.rows(); ++j) {
      const double sigma = std::exp(log_std[j]);
      const double z = (actions(j, i) - mean(j, i)) / sigma;
      density *= std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * std::numbers::pi));
      entropy += 0.5 * std::log(2.0 * std::numbers::pi * std::numbers::e * sigma * sigma);
    }
    total += w[i] * std::log(density) + e[i] * entropy;
  }
  return total;
}

TEST(PPOGaussianPolicy, LogProbAndEntropyMatchTheClosedForms) {
  Rng rng(3);
  const int d = 3, b = 5;
  const Eigen::MatrixXf mean = RandomMatrix(d, b, rng);
  const Eigen::VectorXf log_std = RandomMatrix(d, 1, rng, 0.5);
  const Eigen::MatrixXf actions = RandomMatrix(d, b, rng, 2.0);
  Eigen::MatrixXf logp(1, b);
  DiagGaussianLogProb(mean, log_std, actions, logp);
  for (int i = 0; i < b; ++i) {
    const Eigen::RowVectorXd w = Eigen::RowVectorXd::Unit(b, i);
    const double expected =
        GaussianObjective(mean.cast<double>(), log_std.cast<double>(), actions.cast<double>(), w,
                          Eigen::RowVectorXd::Zero(b));
    EXPECT_NEAR(logp(0, i), expected, 1e-5 * (1.0 + std::abs(expected))) << "sample " << i;
  }
  // H = ½ log((2πe)^d Π σ²)
  double log_det = 0.0;
  for (int j = 0; j < d; ++j) log_det += 2.0 * log_std[j];
  const double h = 0.5 * (d * std::log(2.0 * std::numbers::pi * std::numbers::e) + log_det);
  EXPECT_NEAR(DiagGaussianEntropy(log_std), h, 1e-5);
}

TEST(PPOGaussianPolicy, GradientsMatchCentralDifferences) {
  Rng rng(11);
  const int d = 2, b = 4;
  const Eigen::MatrixXf mean = RandomMatrix(d, b, rng);
  const Eigen::VectorXf log_std = RandomMatrix(d, 1, rng, 0.3);
  const Eigen::MatrixXf actions = RandomMatrix(d, b, rng, 1.5);
  const Eigen::MatrixXf w = RandomMatrix(1, b, rng);
  const Eigen::MatrixXf e = RandomMatrix(1, b, rng);
  Eigen::MatrixXf dmean(d, b);
  Eigen::VectorXf dlog_std(d);
  DiagGaussianBackward(mean, log_std, actions, w, e, dmean, dlog_std);

  const Eigen::MatrixXd m0 = mean.cast<double>();
  const Eigen::VectorXd l0 = log_std.cast<double>();
  const Eigen::MatrixXd a = actions.cast<double>();
  const Eigen::RowVectorXd wd = w.cast<double>(), ed = e.cast<double>();
  const double h = 1e-6;
  for (Eigen::Index k = 0; k < m0.size(); ++k) {
    Eigen::MatrixXd plus = m0, minus = m0;
    plus.data()[k] += h;
    minus.data()[k] -= h;
    const double fd =
        (GaussianObjective(plus, l0, a, wd, ed) - GaussianObjective(minus, l0, a, wd, ed)) /
        (2 * h);
    EXPECT_NEAR(dmean.data()[k], fd, 1e-4 * (1.0 + std::abs(fd))) << "mean entry " << k;
  }
  for (int j = 0; j < d; ++j) {
    Eigen::VectorXd plus = l0, minus = l0;
    plus[j] += h;
    minus[j] -= h;
    const double fd =
        (GaussianObjective(m0, plus, a, wd, ed) - GaussianObjective(m0, minus, a, wd, ed)) /
        (2 * h);
    EXPECT_NEAR(dlog_std[j], fd, 1e-4 * (1.0 + std::abs(fd))) << "log_std " << j;
  }
}

TEST(PPOGaussianPolicy, SamplesHaveTheRequestedMeanAndStd) {
  Rng rng(5);
  const int n = 20000;
  Eigen::MatrixXf mean(2, n);
  mean.row(0).setConstant(1.5f);
  mean.row(1).setConstant(-0.5f);
  Eigen::VectorXf log_std(2);
  log_std << std::log(2.0f), std::log(0.25f);
  Eigen::MatrixXf a(2, n);
  DiagGaussianSample(mean, log_std, rng, a);
  const double sigma[2] = {2.0, 0.25};
  for (int j = 0; j < 2; ++j) {
    const double mu = a.row(j).cast<double>().mean();
    const double var = (a.row(j).cast<double>().array() - mu).square().sum() / (n - 1);
    // 5 standard errors of the mean and of the variance (≈ σ² √(2/n))
    EXPECT_NEAR(mu, mean(j, 0), 5 * sigma[j] / std::sqrt(n));
    EXPECT_NEAR(var, sigma[j] * sigma[j], 5 * sigma[j] * sigma[j] * std::sqrt(2.0 / n));
  }
}

TEST(PPOGaussianPolicy, StartsAtTheInitialStdAndRefusesBadOptions) {
  DiagGaussianPolicyOptions o;
  o.obs_dim = 3;
  o.action_dim = 2;
  o.initial_std = 2.0;
  DiagGaussianPolicy p(o);
  Rng rng(1);
  p.InitOrthogonal(std::sqrt(2.0), 0.01, rng);
  EXPECT_FLOAT_EQ(std::exp(p.log_std()[0]), 2.0f);
  EXPECT_FLOAT_EQ(std::exp(p.log_std()[1]), 2.0f);
  auto message = [](DiagGaussianPolicyOptions bad) {
    try {
      bad.Validate();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DiagGaussianPolicyOptions bad = o;
  bad.initial_std = -1.0;
  EXPECT_NE(message(bad).find("gaussian_policy.initial_std"), std::string::npos) << message(bad);
  bad = o;
  bad.action_dim = 0;
  EXPECT_NE(message(bad).find("gaussian_policy.action_dim"), std::string::npos) << message(bad);
}

// Σ_i w_i log softmax(z_i)[a_i] + Σ_i e_i H(softmax z_i), in double from p = e^z / Σ e^z.
double CategoricalObjective(const Eigen::MatrixXd& logits,
                            const Eigen::MatrixXf& actions,
                            const Eigen::RowVectorXd& w,
                            const Eigen::RowVectorXd& e) {
  double total = 0.0;
  for (Eigen::Index i = 0; i < logits.cols(); ++i) {
    const Eigen::VectorXd ex = logits.col(i).array().exp();
    const Eigen::VectorXd p = ex / ex.sum();
    double h = 0.0;
    for (Eigen::Index k = 0; k < p.size(); ++k) h -= p[k] * std::log(p[k]);
    total += w[i] * std::log(p[static_cast<Eigen::Index>(actions(0, i))]) + e[i] * h;
  }
  return total;
}

TEST(PPOCategoricalPolicy, LogSoftmaxIsNormalisedAndShiftInvariant) {
  Rng rng(2);
  Eigen::MatrixXf z = RandomMatrix(4, 6, rng, 3.0);
  z(0, 0) = 80.0f;  // large logits must not overflow
  Eigen::MatrixXf ls(4, 6), ls_shift(4, 6);
  CategoricalLogSoftmax(z, ls);
  CategoricalLogSoftmax((z.array() + 7.0f).matrix(), ls_shift);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(ls.col(i).array().exp().sum(), 1.0f, 1e-6) << "column " << i;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(ls(k, i), ls_shift(k, i), 2e-5);
    // ls differs from z by one constant per column
    for (int k = 1; k < 4; ++k) EXPECT_NEAR(ls(k, i) - ls(0, i), z(k, i) - z(0, i), 1e-4);
  }
  Eigen::MatrixXf h(1, 6);
  Eigen::MatrixXf uniform = Eigen::MatrixXf::Constant(4, 6, 0.3f), ls_u(4, 6);
  CategoricalLogSoftmax(uniform, ls_u);
  CategoricalEntropy(ls_u, h);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(h(0, i), std::log(4.0), 1e-6);  // H of uniform = log n
}

TEST(PPOCategoricalPolicy, GradientsMatchCentralDifferences) {
  Rng rng(7);
  const int n = 4, b = 5;
  const Eigen::MatrixXf z = RandomMatrix(n, b, rng, 1.5);
  Eigen::MatrixXf actions(1, b);
  for (int i = 0; i < b; ++i) actions(0, i) = static_cast<float>(rng.Below(n));
  const Eigen::MatrixXf w = RandomMatrix(1, b, rng);
  const Eigen::MatrixXf e = RandomMatrix(1, b, rng);
  Eigen::MatrixXf ls(n, b), h(1, b), logp(1, b), dz(n, b);
  CategoricalLogSoftmax(z, ls);
  CategoricalLogProb(ls, actions, logp);
  CategoricalEntropy(ls, h);
  CategoricalBackward(ls, h, actions, w, e, dz);
  const Eigen::RowVectorXd wd = w.cast<double>(), ed = e.cast<double>();
  const Eigen::MatrixXd z0 = z.cast<double>();
  // The forward values against the double objective, one sample at a time.
  for (int i = 0; i < b; ++i) {
    const Eigen::RowVectorXd unit = Eigen::RowVectorXd::Unit(b, i);
    EXPECT_NEAR(logp(0, i), CategoricalObjective(z0, actions, unit, Eigen::RowVectorXd::Zero(b)),
                1e-5);
    EXPECT_NEAR(h(0, i), CategoricalObjective(z0, actions, Eigen::RowVectorXd::Zero(b), unit),
                1e-5);
  }
  const double step = 1e-6;
  for (Eigen::Index k = 0; k < z0.size(); ++k) {
    Eigen::MatrixXd plus = z0, minus = z0;
    plus.data()[k] += step;
    minus.data()[k] -= step;
    const double fd = (CategoricalObjective(plus, actions, wd, ed) -
                       CategoricalObjective(minus, actions, wd, ed)) /
                      (2 * step);
    EXPECT_NEAR(dz.data()[k], fd, 1e-4 * (1.0 + std::abs(fd))) << "logit entry " << k;
  }
}

TEST(PPOCategoricalPolicy, SampleFrequenciesMatchTheProbabilities) {
  Rng rng(9);
  const int n = 20000;
  Eigen::Vector3f z(0.5f, -1.0f, 1.2f);
  Eigen::MatrixXf logits = z.replicate(1, n);
  Eigen::MatrixXf ls(3, n), a(1, n);
  CategoricalLogSoftmax(logits, ls);
  CategoricalSample(ls, rng, a);
  const Eigen::Vector3d ex = z.cast<double>().array().exp();
  const Eigen::Vector3d p = ex / ex.sum();
  for (int k = 0; k < 3; ++k) {
    const double freq = (a.array() == static_cast<float>(k)).cast<double>().sum() / n;
    EXPECT_NEAR(freq, p[k], 5 * std::sqrt(p[k] * (1 - p[k]) / n)) << "action " << k;
  }
  EXPECT_EQ(CategoricalArgmax(z), 2);
  EXPECT_EQ(CategoricalArgmax(Eigen::Vector3f(1.0f, 1.0f, 0.0f)), 0);  // the first maximum
}

TEST(PPOCategoricalPolicy, RefusesActionsThatAreNotIndices) {
  Eigen::MatrixXf ls = Eigen::MatrixXf::Constant(3, 2, std::log(1.0f / 3.0f));
  Eigen::MatrixXf logp(1, 2);
  for (float bad : {3.0f, -1.0f, 0.5f}) {
    Eigen::MatrixXf a(1, 2);
    a << 0.0f, bad;
    try {
      CategoricalLogProb(ls, a, logp, "buffer.actions");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("buffer.actions(0, 1)"), std::string::npos) << e.what();
    }
  }
  CategoricalPolicyOptions o;
  o.obs_dim = 2;
  o.num_actions = 1;
  EXPECT_THROW(o.Validate(), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::agents
