// agents/nn/layer_norm: the forward pass's defining properties (each column normalised to mean 0
// and variance σ²/(σ² + ε), then scaled and shifted) and the hand-written backward pass against two
// oracles: Ceres Jets (forward-mode automatic differentiation of the same equations in double) and
// central differences of the float forward pass itself.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "agents/nn/layer_norm.h"
#include "core/rng.h"

namespace {

using Eigen::MatrixXf;
using Eigen::VectorXf;

// The layer's equations (layer_norm.h) on any scalar type, one column.
template <class T>
std::vector<T> LayerNormJetColumn(const std::vector<T>& x,
                                  const std::vector<T>& gamma,
                                  const std::vector<T>& beta,
                                  double eps) {
  const auto d = static_cast<double>(x.size());
  T mu = T(0.0);
  for (const T& v : x) mu += v;
  mu /= d;
  T var = T(0.0);
  for (const T& v : x) var += (v - mu) * (v - mu);
  var /= d;
  const T r = T(1.0) / sqrt(var + T(eps));
  std::vector<T> y(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) y[k] = gamma[k] * (x[k] - mu) * r + beta[k];
  return y;
}

MatrixXf LayerNormRandomMatrix(int rows, int cols, double scale, mnemo::Rng& rng) {
  MatrixXf m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = static_cast<float>(rng.Normal() * scale + 0.3);
  return m;
}

TEST(LayerNorm, ColumnsHaveZeroMeanAndUnitVarianceBeforeTheAffineMap) {
  mnemo::Rng rng(11);
  const int d = 18, b = 7;
  const MatrixXf x = LayerNormRandomMatrix(d, b, 3.0, rng);
  VectorXf gamma(d), beta(d);
  mnemo::nn::LayerNormInit(gamma, beta);
  EXPECT_TRUE(gamma.isOnes());
  EXPECT_TRUE(beta.isZero());
  MatrixXf x_hat(d, b), y(d, b);
  VectorXf r(b);
  mnemo::nn::LayerNormForward(x, gamma, beta, mnemo::nn::kLayerNormEps, x_hat, r, y);
  for (int j = 0; j < b; ++j) {
    const double mean = x.col(j).cast<double>().mean();
    const double var = (x.col(j).cast<double>().array() - mean).square().mean();
    EXPECT_NEAR(y.col(j).cast<double>().mean(), 0.0, 1e-6);
    // biased variance of y = σ²/(σ² + ε)
    const double vy = y.col(j).cast<double>().array().square().mean();
    EXPECT_NEAR(vy, var / (var + 1e-5), 1e-5);
    EXPECT_NEAR(r[j], 1.0 / std::sqrt(var + 1e-5), 1e-6 * r[j]);
  }
  // the affine map: y = γ x̂ + β
  gamma = VectorXf::LinSpaced(d, -1.0f, 2.0f);
  beta = VectorXf::LinSpaced(d, 0.5f, -0.5f);
  mnemo::nn::LayerNormForward(x, gamma, beta, mnemo::nn::kLayerNormEps, x_hat, r, y);
  for (int j = 0; j < b; ++j)
    for (int k = 0; k < d; ++k) EXPECT_FLOAT_EQ(y(k, j), gamma[k] * x_hat(k, j) + beta[k]);
  // a constant column: σ² = 0, x̂ = 0, y = β (ε keeps it finite)
  MatrixXf c = MatrixXf::Constant(d, 1, 4.0f);
  MatrixXf ch(d, 1), cy(d, 1);
  VectorXf cr(1);
  mnemo::nn::LayerNormForward(c, gamma, beta, mnemo::nn::kLayerNormEps, ch, cr, cy);
  EXPECT_TRUE(ch.isZero());
  EXPECT_TRUE(cy.col(0).isApprox(beta));
}

TEST(LayerNorm, BackwardMatchesCeresJets) {
  constexpr int kD = 6;
  constexpr int kVars = 3 * kD;  // x, γ, β of one column
  using Jet = ceres::Jet<double, kVars>;
  mnemo::Rng rng(5);
  const int b = 4;
  const MatrixXf x = LayerNormRandomMatrix(kD, b, 2.0, rng);
  const MatrixXf w = LayerNormRandomMatrix(kD, b, 1.0, rng);  // L = Σ w ⊙ y
  VectorXf gamma(kD), beta(kD);
  for (int k = 0; k < kD; ++k) {
    gamma[k] = static_cast<float>(rng.Uniform(0.5, 1.5));
    beta[k] = static_cast<float>(rng.Uniform(-0.5, 0.5));
  }
  MatrixXf x_hat(kD, b), y(kD, b), dx(kD, b);
  VectorXf r(b), dgamma(kD), dbeta(kD);
  mnemo::nn::LayerNormForward(x, gamma, beta, mnemo::nn::kLayerNormEps, x_hat, r, y);
  mnemo::nn::LayerNormBackward(w, x_hat, r, gamma, false, dgamma, dbeta, dx);

  Eigen::VectorXd jet_dgamma = Eigen::VectorXd::Zero(kD), jet_dbeta = Eigen::VectorXd::Zero(kD);
  for (int j = 0; j < b; ++j) {
    std::vector<Jet> jx(kD), jg(kD), jb(kD);
    for (int k = 0; k < kD; ++k) {
      jx[k] = Jet(x(k, j), k);
      jg[k] = Jet(gamma[k], kD + k);
      jb[k] = Jet(beta[k], 2 * kD + k);
    }
    const std::vector<Jet> jy = LayerNormJetColumn(jx, jg, jb, 1e-5);
    Jet loss(0.0);
    for (int k = 0; k < kD; ++k) loss += static_cast<double>(w(k, j)) * jy[k];
    for (int k = 0; k < kD; ++k) {
      EXPECT_NEAR(y(k, j), jy[k].a, 1e-5);
      EXPECT_NEAR(dx(k, j), loss.v[k], 1e-5 * (1.0 + std::abs(loss.v[k]))) << k << "," << j;
      jet_dgamma[k] += loss.v[kD + k];
      jet_dbeta[k] += loss.v[2 * kD + k];
    }
  }
  for (int k = 0; k < kD; ++k) {
    EXPECT_NEAR(dgamma[k], jet_dgamma[k], 1e-5 * (1.0 + std::abs(jet_dgamma[k])));
    EXPECT_NEAR(dbeta[k], jet_dbeta[k], 1e-5 * (1.0 + std::abs(jet_dbeta[k])));
  }
  // accumulate adds to what is there
  VectorXf dgamma2 = dgamma, dbeta2 = dbeta;
  MatrixXf dx2(kD, b);
  mnemo::nn::LayerNormBackward(w, x_hat, r, gamma, true, dgamma2, dbeta2, dx2);
  EXPECT_TRUE(dgamma2.isApprox(2.0f * dgamma));
  EXPECT_TRUE(dbeta2.isApprox(2.0f * dbeta));
  EXPECT_TRUE(dx2.isApprox(dx));
}

TEST(LayerNorm, BackwardMatchesCentralDifferencesOfTheFloatForward) {
  mnemo::Rng rng(9);
  const int d = 5, b = 3;
  const MatrixXf x = LayerNormRandomMatrix(d, b, 1.0, rng);
  const MatrixXf w = LayerNormRandomMatrix(d, b, 1.0, rng);
  VectorXf gamma = VectorXf::LinSpaced(d, 0.7f, 1.3f), beta = VectorXf::Constant(d, 0.1f);
  MatrixXf x_hat(d, b), y(d, b), dx(d, b);
  VectorXf r(b), dgamma(d), dbeta(d);
  mnemo::nn::LayerNormForward(x, gamma, beta, mnemo::nn::kLayerNormEps, x_hat, r, y);
  // dx may alias g: pass a copy of w as both
  dx = w;
  mnemo::nn::LayerNormBackward(dx, x_hat, r, gamma, false, dgamma, dbeta, dx);
  auto loss = [&](const MatrixXf& xx, const VectorXf& gg, const VectorXf& bb) {
    MatrixXf h(d, b), yy(d, b);
    VectorXf rr(b);
    mnemo::nn::LayerNormForward(xx, gg, bb, mnemo::nn::kLayerNormEps, h, rr, yy);
    return (w.cast<double>().array() * yy.cast<double>().array()).sum();
  };
  const float h = 1e-2f;
  for (int j = 0; j < b; ++j)
    for (int k = 0; k < d; ++k) {
      MatrixXf xp = x, xm = x;
      xp(k, j) += h;
      xm(k, j) -= h;
      const double fd = (loss(xp, gamma, beta) - loss(xm, gamma, beta)) / (2.0 * h);
      EXPECT_NEAR(dx(k, j), fd, 2e-3 * (1.0 + std::abs(fd))) << k << "," << j;
    }
  for (int k = 0; k < d; ++k) {
    VectorXf gp = gamma, gm = gamma, bp = beta, bm = beta;
    gp[k] += h;
    gm[k] -= h;
    bp[k] += h;
    bm[k] -= h;
    EXPECT_NEAR(dgamma[k], (loss(x, gp, beta) - loss(x, gm, beta)) / (2.0 * h), 2e-3);
    EXPECT_NEAR(dbeta[k], (loss(x, gamma, bp) - loss(x, gamma, bm)) / (2.0 * h), 2e-3);
  }
  // dL/dx is orthogonal to 1 (shifting a column changes nothing)
  for (int j = 0; j < b; ++j) EXPECT_NEAR(dx.col(j).sum(), 0.0f, 1e-5f);
}

}  // namespace
