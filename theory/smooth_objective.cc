#include "theory/smooth_objective.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void RequireTheta(const VectorXd& theta, Index dim) {
  RequireSize(theta.size(), dim, "theta");
  RequireFinite(theta, "theta");
}

// log(1 + exp(−m)), stable for both signs of the margin m.
double LogOnePlusExpNeg(double m) {
  return m > 0.0 ? std::log1p(std::exp(-m)) : -m + std::log1p(std::exp(m));
}

// σ(z) = 1/(1 + e^{−z}), stable for both signs.
double Sigmoid(double z) {
  if (z >= 0.0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

VectorXd StandardNormalVector(Index d, Rng& rng) {
  VectorXd v(d);
  for (Index i = 0; i < d; ++i) v(i) = rng.Normal();
  return v;
}

}  // namespace

// --- QuadraticObjective
// ---------------------------------------------------------------------------

QuadraticObjective::QuadraticObjective(const MatrixXd& H, const VectorXd& theta_star)
    : H_(H), theta_star_(theta_star) {
  RequireNonEmpty(theta_star.size(), "theta_star");
  RequireFinite(theta_star, "theta_star");
  const Index d = theta_star.size();
  if (H.rows() != d || H.cols() != d)
    ThrowInvalid("H", fmt::format("has shape {} x {}, expected {} x {}", H.rows(), H.cols(), d, d));
  RequireFinite(H, "H");
  const double scale = std::max(1.0, H.cwiseAbs().maxCoeff());
  const double asym = (H - H.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-12 * scale)
    ThrowInvalid("H", fmt::format("must be symmetric (max |H - H^T| = {})", FormatNumber(asym)));
  H_ = 0.5 * (H + H.transpose());  // exact symmetry
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(H_);
  spectrum_ = eig.eigenvalues();  // ascending
  // L = ‖H‖₂ = max_i |λ_i|: the largest curvature of J in absolute value.
  const Index top = std::abs(spectrum_(0)) > std::abs(spectrum_(d - 1)) ? 0 : d - 1;
  smoothness_ = std::abs(spectrum_(top));
  top_eigenvector_ = eig.eigenvectors().col(top);
}

double QuadraticObjective::Value(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  const VectorXd delta = theta - theta_star_;  // θ − θ*
  return -0.5 * delta.dot(H_ * delta);         // J = −½ (θ − θ*)ᵀ H (θ − θ*)
}

VectorXd QuadraticObjective::Gradient(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  return -(H_ * (theta - theta_star_));  // ∇J = −H (θ − θ*)
}

MatrixXd QuadraticObjective::Hessian(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  return -H_;  // ∇²J = −H
}

QuadraticObjective QuadraticWithSpectrum(const VectorXd& eigenvalues,
                                         const VectorXd& theta_star,
                                         Rng& rng) {
  const Index d = theta_star.size();
  RequireNonEmpty(d, "theta_star");
  RequireSize(eigenvalues.size(), d, "eigenvalues");
  RequireFinite(eigenvalues, "eigenvalues");
  MatrixXd G(d, d);
  for (Index j = 0; j < d; ++j)
    for (Index i = 0; i < d; ++i) G(i, j) = rng.Normal();  // G_ij ~ N(0, 1)
  const Eigen::HouseholderQR<MatrixXd> qr(G);
  MatrixXd U = qr.householderQ() * MatrixXd::Identity(d, d);  // G = U R
  const MatrixXd R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (Index j = 0; j < d; ++j)
    if (R(j, j) < 0.0) U.col(j) = -U.col(j);  // diag(R) > 0 makes U Haar-distributed (Mezzadri)
  const MatrixXd H = U * eigenvalues.asDiagonal() * U.transpose();  // H = U diag(λ) Uᵀ
  return QuadraticObjective(0.5 * (H + H.transpose()), theta_star);
}

// --- Logistic regression
// --------------------------------------------------------------------------

void LogisticData::Validate() const {
  RequireNonEmpty(X.rows(), "X");
  RequireNonEmpty(X.cols(), "X");
  RequireFinite(X, "X");
  RequireSize(y.size(), X.rows(), "y");
  for (Index i = 0; i < y.size(); ++i)
    if (y(i) != 1.0 && y(i) != -1.0)
      ThrowInvalid("y", fmt::format("entry [{}] must be -1 or +1 (got {})", i, FormatNumber(y(i))));
}

LogisticData SyntheticLogisticData(Index n, Index d, Rng& rng, VectorXd* theta_true) {
  if (n < 1) ThrowInvalid("n", fmt::format("must be >= 1 (got {})", n));
  if (d < 1) ThrowInvalid("d", fmt::format("must be >= 1 (got {})", d));
  const VectorXd theta = StandardNormalVector(d, rng);  // θ_true ~ N(0, I)
  LogisticData data;
  data.X.resize(n, d);
  data.y.resize(n);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < d; ++j) data.X(i, j) = rng.Normal();  // x_i ~ N(0, I)
    const double p = Sigmoid(data.X.row(i).dot(theta));         // P(y_i = +1) = σ(x_iᵀθ_true)
    data.y(i) = rng.Uniform01() < p ? 1.0 : -1.0;
  }
  if (theta_true != nullptr) *theta_true = theta;
  return data;
}

LogisticObjective::LogisticObjective(LogisticData data, double l2_reg)
    : data_(std::move(data)), l2_reg_(l2_reg) {
  data_.Validate();
  RequireNonNegative(l2_reg, "l2_reg");
  const double n = static_cast<double>(data_.X.rows());
  const double gram_max =
      Eigen::SelfAdjointEigenSolver<MatrixXd>(data_.X.transpose() * data_.X, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .maxCoeff();                           // λ_max(XᵀX)
  smoothness_ = gram_max / (4.0 * n) + l2_reg_;  // L = λ_max(XᵀX)/(4n) + ℓ₂, as σ(1−σ) ≤ ¼
}

double LogisticObjective::Value(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  const VectorXd margins = data_.y.cwiseProduct(data_.X * theta);  // m_i = y_i x_iᵀθ
  double loss = 0.0;
  for (Index i = 0; i < margins.size(); ++i) loss += LogOnePlusExpNeg(margins(i));
  const double n = static_cast<double>(margins.size());
  return -loss / n - 0.5 * l2_reg_ * theta.squaredNorm();  // J = −(1/n)Σ log(1+e^{−m}) − ℓ₂/2‖θ‖²
}

VectorXd LogisticObjective::Gradient(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  const VectorXd margins = data_.y.cwiseProduct(data_.X * theta);  // m_i
  VectorXd weights(margins.size());
  for (Index i = 0; i < margins.size(); ++i)
    weights(i) = data_.y(i) * Sigmoid(-margins(i));  // y_i σ(−m_i) = −∂/∂(x_iᵀθ) log(1+e^{−m_i})
  const double n = static_cast<double>(margins.size());
  return data_.X.transpose() * weights / n - l2_reg_ * theta;  // ∇J = (1/n) Xᵀw − ℓ₂θ
}

MatrixXd LogisticObjective::Hessian(const VectorXd& theta) const {
  RequireTheta(theta, dim());
  const VectorXd margins = data_.y.cwiseProduct(data_.X * theta);
  VectorXd curvature(margins.size());
  for (Index i = 0; i < margins.size(); ++i) {
    const double s = Sigmoid(margins(i));
    curvature(i) = s * (1.0 - s);  // σ(m_i)(1 − σ(m_i)) ∈ (0, ¼]
  }
  const double n = static_cast<double>(margins.size());
  // ∇²J = −(1/n) Xᵀ diag(σ(1−σ)) X − ℓ₂ I.
  return -(data_.X.transpose() * curvature.asDiagonal() * data_.X) / n -
         l2_reg_ * MatrixXd::Identity(dim(), dim());
}

MaximiseResult NewtonMaximise(const SmoothObjective& objective,
                              const VectorXd& theta0,
                              double tol,
                              int max_iterations) {
  RequireTheta(theta0, objective.dim());
  RequirePositive(tol, "tol");
  if (max_iterations < 1)
    ThrowInvalid("max_iterations", fmt::format("must be >= 1 (got {})", max_iterations));
  MaximiseResult result;
  VectorXd theta = theta0;
  double value = objective.Value(theta);
  VectorXd grad = objective.Gradient(theta);
  for (int k = 0; k < max_iterations && grad.norm() > tol; ++k) {
    const Eigen::LDLT<MatrixXd> neg_hessian(-objective.Hessian(theta));  // −∇²J ≻ 0 if concave
    if (neg_hessian.info() != Eigen::Success || !neg_hessian.isPositive()) break;
    const VectorXd step = neg_hessian.solve(grad);  // p = (−∇²J)^{-1} ∇J, an ascent direction
    double t = 1.0;
    VectorXd candidate = theta + step;
    double candidate_value = objective.Value(candidate);
    // Armijo: J(θ + t p) ≥ J(θ) + ¼ t ⟨∇J, p⟩; halve t otherwise.
    while (candidate_value < value + 0.25 * t * grad.dot(step) && t > 1e-12) {
      t *= 0.5;
      candidate = theta + t * step;
      candidate_value = objective.Value(candidate);
    }
    if (!(candidate_value >= value)) break;  // no ascent possible at working precision
    theta = candidate;
    value = candidate_value;
    grad = objective.Gradient(theta);
    result.iterations = k + 1;
  }
  result.theta = theta;
  result.value = value;
  result.gradient_norm = grad.norm();
  result.converged = result.gradient_norm <= tol;
  return result;
}

// --- Gradient-noise model
// -------------------------------------------------------------------------

void GradientNoiseModel::Validate() const {
  RequireNonNegative(sigma2_noise, "sigma2_noise");
  RequireNonNegative(kappa_var, "kappa_var");
  RequireInRange(rho_corr, -1.0, 1.0, "rho_corr");
}

GradientEstimates SampleGradientEstimates(const GradientNoiseModel& model,
                                          const VectorXd& g,
                                          const VectorXd& bias,
                                          Rng& rng) {
  model.Validate();
  RequireNonEmpty(g.size(), "g");
  RequireFinite(g, "g");
  RequireSize(bias.size(), g.size(), "bias");
  RequireFinite(bias, "bias");
  const Index d = g.size();
  const double s = std::sqrt(model.sigma2_noise / static_cast<double>(d));  // per-coordinate std
  const double rho = model.rho_corr;
  const double rho_perp = std::sqrt(std::max(0.0, 1.0 - rho * rho));  // √(1 − ρ²)
  const double sqrt_kappa = std::sqrt(model.kappa_var);               // √κ
  GradientEstimates out;
  out.xi.resize(d);
  out.zeta.resize(d);
  for (Index j = 0; j < d; ++j) {
    const double z = rng.Normal();                                  // ξ_j / s
    const double z_prime = rng.Normal();                            // ξ'_j / s, independent of ξ
    out.xi(j) = s * z;                                              // ξ_j ~ N(0, σ²/d)
    out.zeta(j) = sqrt_kappa * s * (rho * z + rho_perp * z_prime);  // ζ = √κ(ρξ + √(1−ρ²)ξ')
  }
  out.g_hat = g + out.xi;           // ĝ = g + ξ
  out.g_bar = g + bias + out.zeta;  // ḡ = g + b + ζ
  return out;
}

VectorXd BiasWithNorm(const VectorXd& direction, double bias_norm) {
  RequireNonNegative(bias_norm, "bias_norm");
  RequireFinite(direction, "direction");
  const double norm = direction.norm();
  if (!(norm > 0.0)) ThrowInvalid("direction", "must be non-zero");
  return bias_norm / norm * direction;  // b = B u/‖u‖, ‖b‖ = B
}

VectorXd RandomBias(Index d, double bias_norm, Rng& rng) {
  if (d < 1) ThrowInvalid("d", fmt::format("must be >= 1 (got {})", d));
  VectorXd u = StandardNormalVector(d, rng);  // isotropic direction
  while (!(u.norm() > 0.0)) u = StandardNormalVector(d, rng);
  return BiasWithNorm(u, bias_norm);
}

double FusedVarianceFactor(double beta_mix, double kappa_var, double rho_corr) {
  RequireInRange(beta_mix, 0.0, 1.0, "beta_mix");
  RequireNonNegative(kappa_var, "kappa_var");
  RequireInRange(rho_corr, -1.0, 1.0, "rho_corr");
  const double b = beta_mix;
  // χ = (1 − β)² + β²κ + 2β(1 − β)ρ√κ  (Lemma B.1).
  return (1.0 - b) * (1.0 - b) + b * b * kappa_var +
         2.0 * b * (1.0 - b) * rho_corr * std::sqrt(kappa_var);
}

VectorXd FusedDirectionMean(const VectorXd& g, const VectorXd& bias, double beta_mix) {
  RequireInRange(beta_mix, 0.0, 1.0, "beta_mix");
  RequireSize(bias.size(), g.size(), "bias");
  return g + beta_mix * bias;  // E d = (1 − β) g + β (g + b) = g + β b
}

double FusedDirectionSecondMoment(const GradientNoiseModel& model,
                                  const VectorXd& g,
                                  const VectorXd& bias,
                                  double beta_mix) {
  model.Validate();
  const double chi = FusedVarianceFactor(beta_mix, model.kappa_var, model.rho_corr);
  // E‖d‖² = ‖E d‖² + E‖(1 − β)ξ + βζ‖² = ‖g + βb‖² + χσ².
  return FusedDirectionMean(g, bias, beta_mix).squaredNorm() + chi * model.sigma2_noise;
}

}  // namespace mnemo::theory
