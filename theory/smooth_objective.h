// L-smooth objectives and the gradient-noise model of App. B (assumptions (A1)–(A2), Lemmas B.1,
// B.2, Theorem B.3): fixtures with known gradients, smoothness constants and noise moments.
//
// The paper ASCENDS: θ_{t+1} = θ_t + η d_t with d_t = (1 − β) ĝ_t + β ḡ_t, so every objective here
// is a J to be maximised. (A1) L-smoothness is used in the two-sided form
//   |J(θ') − J(θ) − ⟨∇J(θ), θ' − θ⟩| ≤ (L/2) ‖θ' − θ‖²,                                  (A1)
// equivalent to ‖∇²J‖₂ ≤ L for C² functions. (The paper states only the upper half; an ascent
// analysis needs the lower half J(θ') ≥ J(θ) + ⟨∇J, θ' − θ⟩ − (L/2)‖θ' − θ‖².)
//
// Objectives:
//   QuadraticObjective      J(θ) = −½ (θ − θ*)ᵀ H (θ − θ*),  H = U diag(λ) Uᵀ symmetric,
//                           ∇J = −H (θ − θ*),  ∇²J = −H,  L = max_i |λ_i|  (= λ_max(H) if H ⪰ 0,
//                           the sharp constant). For H ⪰ 0, J* = sup J = 0 at θ*.
//   LogisticObjective       J(θ) = −(1/n) Σ_i log(1 + exp(−y_i x_iᵀθ)) − (ℓ₂/2) ‖θ‖²,  y_i ∈ {±1},
//                           ∇J = (1/n) Σ_i y_i σ(−y_i x_iᵀθ) x_i − ℓ₂ θ,
//                           ∇²J = −(1/n) Xᵀ diag(σ(m_i)(1 − σ(m_i))) X − ℓ₂ I,   m_i = y_i x_iᵀθ,
//                           L = λ_max(XᵀX)/(4n) + ℓ₂   (σ(1 − σ) ≤ ¼; an upper bound, not sharp).
//                           Strongly concave for ℓ₂ > 0: J* is attained, found by Newton's method.
//
// Gradient-noise model of (A2), given the true gradient g_t and a bias vector b_t (‖b_t‖ = B_t):
//   ĝ_t = g_t + ξ_t,           ξ_t ~ N(0, (σ²/d) I_d)                E‖ξ_t‖² = σ²
//   ḡ_t = g_t + b_t + ζ_t,     ζ_t = √κ (ρ ξ_t + √(1 − ρ²) ξ'_t),    ξ'_t ⫫ ξ_t, same law as ξ_t
// so that, exactly: E ĝ = g, E ḡ = g + b, E‖ζ‖² = κσ², Corr(ξ_j, ζ_j) = ρ for every coordinate j
// (and E⟨ξ, ζ⟩ = ρ√κ σ²), i.e. the equalities of (A2) hold with B_t = ‖b_t‖. Then for the fused
// direction d = (1 − β) ĝ + β ḡ (Lemmas B.1, B.2; here with equality)
//   E d = g + β b,   E‖d‖² = ‖g + β b‖² + χ σ²,   χ(β, κ, ρ) = (1 − β)² + β² κ + 2β(1 − β) ρ √κ.
// (For κ = 0, ζ ≡ 0 and ρ is vacuous.) Names follow proofs_notes/notation.md: sigma2_noise = σ²,
// kappa_var = κ, rho_corr = ρ_t, beta_mix = β.
#pragma once

#include <Eigen/Core>

#include "core/rng.h"

namespace mnemo::theory {

// A twice-differentiable objective J: R^d → R to be maximised, with a known smoothness constant.
class SmoothObjective {
 public:
  virtual ~SmoothObjective() = default;
  virtual Eigen::Index dim() const = 0;
  // J(θ), ∇J(θ), ∇²J(θ). Throw InvalidArgument (field "theta") on a wrong size or non-finite θ.
  virtual double Value(const Eigen::VectorXd& theta) const = 0;
  virtual Eigen::VectorXd Gradient(const Eigen::VectorXd& theta) const = 0;
  virtual Eigen::MatrixXd Hessian(const Eigen::VectorXd& theta) const = 0;
  // L such that (A1) holds for all θ, θ' (equivalently sup_θ ‖∇²J(θ)‖₂ ≤ L).
  virtual double SmoothnessConstant() const = 0;
};

class QuadraticObjective final : public SmoothObjective {
 public:
  // H symmetric (within 1e-12 relative) and finite; theta_star of matching size.
  QuadraticObjective(const Eigen::MatrixXd& H, const Eigen::VectorXd& theta_star);

  Eigen::Index dim() const override { return theta_star_.size(); }
  double Value(const Eigen::VectorXd& theta) const override;
  Eigen::VectorXd Gradient(const Eigen::VectorXd& theta) const override;
  Eigen::MatrixXd Hessian(const Eigen::VectorXd& theta) const override;
  double SmoothnessConstant() const override { return smoothness_; }

  const Eigen::MatrixXd& H() const { return H_; }
  const Eigen::VectorXd& theta_star() const { return theta_star_; }
  // Eigenvalues of H, ascending.
  const Eigen::VectorXd& spectrum() const { return spectrum_; }
  // An eigenvector of H for the eigenvalue of largest |λ| (the direction where (A1) is tight).
  const Eigen::VectorXd& top_eigenvector() const { return top_eigenvector_; }

 private:
  Eigen::MatrixXd H_;
  Eigen::VectorXd theta_star_;
  Eigen::VectorXd spectrum_;
  Eigen::VectorXd top_eigenvector_;
  double smoothness_ = 0.0;
};

// H = U diag(eigenvalues) Uᵀ with U a Haar-random orthogonal matrix (QR of a Gaussian matrix, signs
// fixed so that R has a positive diagonal). eigenvalues may have any sign; theta_star sets the
// size.
QuadraticObjective QuadraticWithSpectrum(const Eigen::VectorXd& eigenvalues,
                                         const Eigen::VectorXd& theta_star,
                                         Rng& rng);

// A binary classification data set: rows of X are the features x_iᵀ, y_i ∈ {−1, +1}.
struct LogisticData {
  Eigen::MatrixXd X;      ///< n × d
  Eigen::VectorXd y;      ///< n labels in {−1, +1}
  void Validate() const;  // throws InvalidArgument naming X / y
};

// x_i ~ N(0, I_d) i.i.d., θ_true ~ N(0, I_d), y_i = +1 with probability σ(x_iᵀθ_true), else −1.
// Returns the data; theta_true (if non-null) receives the generating parameter.
LogisticData SyntheticLogisticData(Eigen::Index n,
                                   Eigen::Index d,
                                   Rng& rng,
                                   Eigen::VectorXd* theta_true = nullptr);

class LogisticObjective final : public SmoothObjective {
 public:
  // l2_reg = ℓ₂ ≥ 0 (the L2-regularisation strength; named apart from the paper's λ's).
  LogisticObjective(LogisticData data, double l2_reg);

  Eigen::Index dim() const override { return data_.X.cols(); }
  double Value(const Eigen::VectorXd& theta) const override;
  Eigen::VectorXd Gradient(const Eigen::VectorXd& theta) const override;
  Eigen::MatrixXd Hessian(const Eigen::VectorXd& theta) const override;
  double SmoothnessConstant() const override { return smoothness_; }

  const LogisticData& data() const { return data_; }
  double l2_reg() const { return l2_reg_; }

 private:
  LogisticData data_;
  double l2_reg_ = 0.0;
  double smoothness_ = 0.0;
};

struct MaximiseResult {
  Eigen::VectorXd theta;     ///< the maximiser found
  double value = 0;          ///< J(theta)
  double gradient_norm = 0;  ///< ‖∇J(theta)‖
  int iterations = 0;
  bool converged = false;  ///< gradient_norm ≤ tol
};

// Damped Newton ascent θ ← θ − t (∇²J)^{-1} ∇J with backtracking on J (Armijo, t halved), from
// theta0, until ‖∇J‖ ≤ tol. Meant for strictly concave J (logistic with ℓ₂ > 0, quadratics with
// H ≻ 0), where it converges quadratically to the unique maximiser; reports non-convergence.
MaximiseResult NewtonMaximise(const SmoothObjective& objective,
                              const Eigen::VectorXd& theta0,
                              double tol = 1e-12,
                              int max_iterations = 100);

// --- Gradient-noise model of (A2) ----------------------------------------------------------------

struct GradientNoiseModel {
  double sigma2_noise = 1.0;  ///< σ² = E‖ξ‖² ≥ 0 (default 1)
  double kappa_var = 0.5;  ///< κ = E‖ζ‖²/σ² ≥ 0; (A2) asks κ ∈ [0, 1), larger κ is allowed for
                           ///< counterexamples (default 0.5)
  double rho_corr = 0.0;  ///< ρ = Corr(ξ_j, ζ_j) ∈ [−1, 1] (default 0)
  // Throws InvalidArgument naming sigma2_noise / kappa_var / rho_corr.
  void Validate() const;
};

// One draw of the two estimators and their noises (ĝ = g + ξ, ḡ = g + b + ζ).
struct GradientEstimates {
  Eigen::VectorXd g_hat;  ///< ĝ_t, unbiased
  Eigen::VectorXd g_bar;  ///< ḡ_t, biased by b_t
  Eigen::VectorXd xi;     ///< ξ_t = ĝ_t − g_t
  Eigen::VectorXd zeta;   ///< ζ_t = ḡ_t − E[ḡ_t] = ḡ_t − g_t − b_t
};

// Draws ξ, ξ' (2d standard normals, ξ first, coordinate by coordinate) and forms the estimators as
// in the header comment. g and bias must have the same non-zero size.
GradientEstimates SampleGradientEstimates(const GradientNoiseModel& model,
                                          const Eigen::VectorXd& g,
                                          const Eigen::VectorXd& bias,
                                          Rng& rng);

// b = B u/‖u‖ for a non-zero direction u, B = bias_norm ≥ 0: a bias of norm exactly B_t.
Eigen::VectorXd BiasWithNorm(const Eigen::VectorXd& direction, double bias_norm);
// A bias of norm B in a uniformly random direction (normalised Gaussian).
Eigen::VectorXd RandomBias(Eigen::Index d, double bias_norm, Rng& rng);

// χ(β, κ, ρ) = (1 − β)² + β²κ + 2β(1 − β)ρ√κ, the exact variance factor of Lemma B.1.
double FusedVarianceFactor(double beta_mix, double kappa_var, double rho_corr);
// The exact moments of d = (1 − β)ĝ + βḡ under the model: E d = g + βb and
// E‖d‖² = ‖g + βb‖² + χσ² (Lemma B.2 with equality).
Eigen::VectorXd FusedDirectionMean(const Eigen::VectorXd& g,
                                   const Eigen::VectorXd& bias,
                                   double beta_mix);
double FusedDirectionSecondMoment(const GradientNoiseModel& model,
                                  const Eigen::VectorXd& g,
                                  const Eigen::VectorXd& bias,
                                  double beta_mix);

}  // namespace mnemo::theory
