#include "agents/nn/layer_norm.h"

#include <cmath>

#include "core/errors.h"

namespace mnemo::nn {

void LayerNormInit(Eigen::Ref<Eigen::VectorXf> gamma, Eigen::Ref<Eigen::VectorXf> beta) {
  gamma.setOnes();  // weight 1
  beta.setZero();   // bias 0
}

void LayerNormForward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                      const Eigen::Ref<const Eigen::VectorXf>& gamma,
                      const Eigen::Ref<const Eigen::VectorXf>& beta,
                      float eps,
                      Eigen::Ref<Eigen::MatrixXf> x_hat,
                      Eigen::Ref<Eigen::VectorXf> inv_std,
                      Eigen::Ref<Eigen::MatrixXf> y) {
  const Eigen::Index d = x.rows(), b = x.cols();
  MNEMO_CHECK(d >= 1 && gamma.size() == d && beta.size() == d);
  MNEMO_CHECK(x_hat.rows() == d && x_hat.cols() == b && y.rows() == d && y.cols() == b);
  MNEMO_CHECK(inv_std.size() == b);
  const double inv_d = 1.0 / static_cast<double>(d);
  for (Eigen::Index j = 0; j < b; ++j) {
    double sum = 0.0;
    for (Eigen::Index k = 0; k < d; ++k) sum += x(k, j);
    const double mu = sum * inv_d;  // μ
    double ss = 0.0;
    for (Eigen::Index k = 0; k < d; ++k) {
      const double c = static_cast<double>(x(k, j)) - mu;
      ss += c * c;
    }
    const double var = ss * inv_d;                                     // σ², biased
    const double r = 1.0 / std::sqrt(var + static_cast<double>(eps));  // r = 1/√(σ² + ε)
    inv_std[j] = static_cast<float>(r);
    for (Eigen::Index k = 0; k < d; ++k) {
      const auto xh = static_cast<float>((static_cast<double>(x(k, j)) - mu) * r);  // x̂
      x_hat(k, j) = xh;
      y(k, j) = gamma[k] * xh + beta[k];  // γ x̂ + β
    }
  }
}

void LayerNormBackward(const Eigen::Ref<const Eigen::MatrixXf>& g,
                       const Eigen::Ref<const Eigen::MatrixXf>& x_hat,
                       const Eigen::Ref<const Eigen::VectorXf>& inv_std,
                       const Eigen::Ref<const Eigen::VectorXf>& gamma,
                       bool accumulate,
                       Eigen::Ref<Eigen::VectorXf> dgamma,
                       Eigen::Ref<Eigen::VectorXf> dbeta,
                       Eigen::Ref<Eigen::MatrixXf> dx) {
  const Eigen::Index d = g.rows(), b = g.cols();
  MNEMO_CHECK(x_hat.rows() == d && x_hat.cols() == b && inv_std.size() == b);
  MNEMO_CHECK(gamma.size() == d && dgamma.size() == d && dbeta.size() == d);
  MNEMO_CHECK(dx.rows() == d && dx.cols() == b);
  if (!accumulate) {
    dgamma.setZero();
    dbeta.setZero();
  }
  // dL/dγ = Σ g ⊙ x̂, dL/dβ = Σ g (before dx overwrites g when they alias)
  for (Eigen::Index k = 0; k < d; ++k) {
    double sg = 0.0, sgx = 0.0;
    for (Eigen::Index j = 0; j < b; ++j) {
      sg += g(k, j);
      sgx += static_cast<double>(g(k, j)) * x_hat(k, j);
    }
    dgamma[k] += static_cast<float>(sgx);
    dbeta[k] += static_cast<float>(sg);
  }
  const double inv_d = 1.0 / static_cast<double>(d);
  for (Eigen::Index j = 0; j < b; ++j) {
    double m1 = 0.0, m2 = 0.0;  // mean(ĝ), mean(ĝ ⊙ x̂), ĝ = γ ⊙ g
    for (Eigen::Index k = 0; k < d; ++k) {
      const double gh = static_cast<double>(gamma[k]) * g(k, j);
      m1 += gh;
      m2 += gh * x_hat(k, j);
    }
    m1 *= inv_d;
    m2 *= inv_d;
    const double r = inv_std[j];
    for (Eigen::Index k = 0; k < d; ++k) {
      const double gh = static_cast<double>(gamma[k]) * g(k, j);
      dx(k, j) = static_cast<float>(r * (gh - m1 - x_hat(k, j) * m2));  // r (ĝ − m₁ − x̂ m₂)
    }
  }
}

}  // namespace mnemo::nn
