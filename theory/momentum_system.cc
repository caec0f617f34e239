#include "theory/momentum_system.h"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace mnemo::theory {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void TanhPolicy::Validate() const {
  RequireNonEmpty(U.rows(), "U");
  RequireNonEmpty(U.cols(), "U");
  RequireFinite(U, "U");
  RequireNonNegative(epsilon, "epsilon");
  if (action_dim < 1) ThrowInvalid("action_dim", fmt::format("must be >= 1 (got {})", action_dim));
}

VectorXd TanhPolicy::Action(const VectorXd& theta, const VectorXd& s) const {
  Validate();
  RequireSize(theta.size(), ParamDim(), "theta");
  RequireSize(s.size(), U.cols(), "s");
  const Index da = action_dim;
  const VectorXd phi = (U * s).array().tanh().matrix();  // φ(s) = tanh(U s)
  const Eigen::Map<const MatrixXd> W(theta.data() + da, da, U.rows());
  return theta.head(da) + epsilon * W * phi;  // π_θ(s) = b + ε W φ(s)
}

MatrixXd TanhPolicy::Jacobian(const VectorXd& s) const {
  Validate();
  RequireSize(s.size(), U.cols(), "s");
  const Index da = action_dim;
  const VectorXd phi = (U * s).array().tanh().matrix();
  MatrixXd J = MatrixXd::Zero(ParamDim(), da);
  J.topRows(da).setIdentity();  // ∂π/∂b = I
  // ∂π_k/∂W_{kj} = ε φ_j(s); W_{kj} sits at da + k + da·j in θ (column-major vec).
  for (Index j = 0; j < U.rows(); ++j)
    for (Index k = 0; k < da; ++k) J(da + k + da * j, k) = epsilon * phi(j);
  return J;
}

LeastSquaresCertificate MinimalResidual(const MatrixXd& G, const VectorXd& b) {
  RequireNonEmpty(G.cols(), "G");
  RequireSize(b.size(), G.rows(), "b");
  RequireFinite(G, "G");
  RequireFinite(b, "b");
  LeastSquaresCertificate out;
  Eigen::JacobiSVD<MatrixXd> svd(G, Eigen::ComputeThinU | Eigen::ComputeThinV);
  out.alpha = svd.solve(b);              // α̂ = argmin ‖Gα − b‖
  const VectorXd r = b - G * out.alpha;  // r̂
  const double b_norm = b.norm();
  out.sigma_min = svd.singularValues().minCoeff();
  if (b_norm == 0.0) {
    out.relative_residual = 0.0;
    out.certified_lower = 0.0;
    return out;
  }
  out.relative_residual = r.norm() / b_norm;
  const double u = std::numeric_limits<double>::epsilon() / 2;
  const double g_norm = G.norm();
  const double sigma_lo = out.sigma_min - 1e-13 * g_norm;
  const double delta = 8.0 * u * static_cast<double>(G.rows() + 1) *
                       (b_norm + g_norm * out.alpha.norm());  // rounding of r̂
  if (sigma_lo > 0.0) {
    // Optimality defect ‖Gᵀ r̂‖, plus a bound on its own rounding.
    const double e = (G.transpose() * r).norm() +
                     8.0 * u * static_cast<double>(G.rows() + 1) * g_norm * r.norm();
    const double sq = r.squaredNorm() - (e / sigma_lo) * (e / sigma_lo);
    if (sq > 0.0) out.certified_lower = std::max(0.0, std::sqrt(sq) - delta) / b_norm;
  }
  return out;
}

}  // namespace mnemo::theory
