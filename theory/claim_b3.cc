// Claim B.3 — Theorem B.3 (App. B.3, "Convergence to a noise/bias neighborhood"), as the paper
// states it:
//
//   Under (A1)–(A2) and update θ_{t+1} = θ_t + η d_t, if η ≤ 1/(2L), then
//     min_{0≤t≤T−1} E‖g_t‖² ≤ 2(J(θ_0) − J*)/(ηT) + 2βG B̄_T + Lη(χ̄_T σ² + 2β² B̄²_T),     (18)
//   B̄_T = (1/T) Σ_t B_t, B̄²_T = (1/T) Σ_t B_t², χ̄_T = (1/T) Σ_t χ_t(β, κ, ρ_t) ≤ 1.
//
// The update ASCENDS (J is the return), but the proof inserts the lower bound
// E⟨g_t, d_t⟩ ≥ ‖g_t‖² − βGB_t into the UPPER bound of L-smoothness and ends with J(θ_T) ≥ J*:
// that is the proof for DESCENT θ_{t+1} = θ_t − η d_t on a J to be minimised, J* = inf J. It also
// uses Lemma B.2, whose χ_t fails under (A2)'s bounds when ρ_t < 0 (proofs_notes/B.2.md).
//
// Readings, each audited on its own:
//   R1  as written, J* = sup J (J maximised): ascent, bound with J(θ₀) − J* ≤ 0;
//   R2  as written, J* = inf J (what the proof's J(θ_T) ≥ J* needs): ascent;
//   R3a the proof's descent θ − ηd on J minimised, J* = inf J, (A2) with equalities;
//   R3b the same with (A2) as written (bounds), vector correlation;
//   R3c the same with (A2) equalities and coordinatewise correlation, anisotropic (d = 2);
//   R4  corrected: ascent θ + ηd on J maximised, J* = sup J, J* − J(θ₀) in place of J(θ₀) − J*,
//       χ_t⁺ = χ(β, κ, max(ρ_t, 0)) in place of χ_t, L the two-sided smoothness constant
//       (equivalently: descent on −J); checked on every family, both orientations;
//   R5  R4 with (A1) as the paper writes it (one-sided: J(θ') ≤ J(θ) + ⟨∇J, θ' − θ⟩ +
//       (L/2)‖θ' − θ‖², which any concave J meets for every L > 0): why R4 needs the two-sided L.
//
// Evaluation. On quadratics the iterates are affine in the noises, so the mean and covariance of
// θ_t evolve linearly and E‖g_t‖² is computed EXACTLY from them, whatever the noise law; the noise
// is a linear map of i.i.d. Rademacher signs, so ‖g_t‖ is bounded and (A1)'s G exists (a rigorous
// bound for all t, below). Logistic (fixture) and Huber objectives run noise-free. Violations of
// the readings that are refuted are evaluated exactly in rational arithmetic on dyadic 1-D/2-D
// instances (theory/app_b_moments.h); the broad families are evaluated in double and a violation
// there must exceed a relative tolerance of 1e-9.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "theory/app_b_moments.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/smooth_objective.h"

namespace mnemo::theory {
namespace {

using app_b::Bernoulli;
using app_b::Chi;
using app_b::ChiPlus;
using app_b::DyadicUniform;
using app_b::Exact;
using app_b::FusedNoiseVariance;
using app_b::Rational;
using app_b::ToDouble;
using app_b::UniformInt;
using app_b::UnitCircleRational;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kRelTol = 1e-9;    // double-evaluated violations must exceed this
constexpr double kExactTol = 1e-9;  // exact violations must exceed this (absolute)

// ------------------------------------------------------------------------------------------------
// The right side of (18) and its variants, from the numbers of one run.
struct BoundTerms {
  double eta = 0, L = 0, beta = 0, G = 0;
  int T = 1;
  double b_mean = 0;   // B̄_T
  double b2_mean = 0;  // B̄²_T = (1/T) Σ B_t²
  double sigma2 = 0, chi = 0, chi_plus = 0;
  // 2·gap/(ηT) + 2βG B̄ + Lη(χσ² + 2β² B̄²), with χ or χ⁺.
  double Rhs(double gap, bool use_chi_plus) const {
    const double c = use_chi_plus ? chi_plus : chi;
    return 2.0 * gap / (eta * T) + 2.0 * beta * G * b_mean +
           L * eta * (c * sigma2 + 2.0 * beta * beta * b2_mean);
  }
};

bool ExceedsDouble(double lhs, double rhs) {
  return lhs - rhs > kRelTol * (std::abs(lhs) + std::abs(rhs)) + 1e-300;
}

// Worst case of one reading over a family.
struct Tally {
  int n = 0;
  int violations = 0;
  double max_ratio = -std::numeric_limits<double>::infinity();   // max lhs/rhs over rhs > 0
  double max_excess = -std::numeric_limits<double>::infinity();  // max lhs − rhs
  void Add(double lhs, double rhs) {
    ++n;
    if (ExceedsDouble(lhs, rhs)) ++violations;
    if (rhs > 0) max_ratio = std::max(max_ratio, lhs / rhs);
    max_excess = std::max(max_excess, lhs - rhs);
  }
};

// ------------------------------------------------------------------------------------------------
// Quadratics with bounded noise, exact second moments.

enum class B3NoiseKind { kNone, kEqualities, kVectorBounds, kCoordinatewise };

struct QuadInstance {
  QuadInstance(int orientation_in, B3NoiseKind kind_in, QuadraticObjective objective_in)
      : orientation(orientation_in), kind(kind_in), objective(std::move(objective_in)) {}
  int orientation = 1;  // +1: ascent θ + ηd on J = −½uᵀHu (sup J = 0); −1: descent θ − ηd on −J
  B3NoiseKind kind = B3NoiseKind::kNone;
  QuadraticObjective objective;  // J(θ) = −½(θ − θ*)ᵀH(θ − θ*), H ⪰ 0, L = λ_max(H)
  VectorXd theta0;
  double eta = 0, beta = 0;
  int T = 1;
  std::vector<VectorXd> bias;  // b_t, t < T (deterministic)
  MatrixXd M_xi, M_zeta;       // ξ_t = M_xi ε_t, ζ_t = M_zeta ε_t, ε_t ∈ {±1}^{2d} i.i.d.
  double sigma2 = 0, sqrt_kappa = 0, rho = 0;  // (A2)'s σ², √κ, ρ_t for this instance
};

struct QuadRun {
  double lhs = 0;  // min_{t<T} E‖g_t‖²
  double opt_gap = 0;  // sup J − J(θ₀) = ½ u₀ᵀHu₀ (= F(θ₀) − inf F for descent on F = −J)
  double G_rigorous = 0;  // a.s. bound on ‖g_t‖ for all t ≥ 0
  double G_observed = 0;  // max_{t<T} ‖g_t‖ when noise-free (else = G_rigorous)
  BoundTerms terms;       // with G = G_rigorous
};

QuadRun RunQuadratic(const QuadInstance& in) {
  const QuadraticObjective& J = in.objective;
  const MatrixXd& H = J.H();
  const Index d = J.dim();
  const double L = J.SmoothnessConstant();
  const double s = in.orientation;
  const MatrixXd A = MatrixXd::Identity(d, d) - in.eta * H;            // u ↦ (I − ηH)u
  const MatrixXd N = (1.0 - in.beta) * in.M_xi + in.beta * in.M_zeta;  // n = (1−β)ξ + βζ = Nε
  const MatrixXd noise_cov = N * N.transpose();                        // Cov(n) = N Nᵀ
  QuadRun run;
  VectorXd m = in.theta0 - J.theta_star();  // E u_t, u = θ − θ*
  MatrixXd P = MatrixXd::Zero(d, d);        // Cov u_t
  run.lhs = std::numeric_limits<double>::infinity();
  double b_sum = 0, b2_sum = 0, g_max = 0;
  for (int t = 0; t < in.T; ++t) {
    // E‖g_t‖² = ‖H E u_t‖² + tr(H Cov(u_t) H)  (g = ∓Hu for J, −J).
    const double e_g2 = (H * m).squaredNorm() + (H * P * H).trace();
    run.lhs = std::min(run.lhs, e_g2);
    g_max = std::max(g_max, (H * m).norm());
    b_sum += in.bias[t].norm();
    b2_sum += in.bias[t].squaredNorm();
    // Ascent: u⁺ = u + η(−Hu + βb + n); descent on −J: u⁺ = u − η(Hu + βb + n).
    m = A * m + s * in.eta * in.beta * in.bias[t];
    P = A * P * A.transpose() + in.eta * in.eta * noise_cov;
  }
  const VectorXd u0 = in.theta0 - J.theta_star();
  run.opt_gap = 0.5 * u0.dot(H * u0);
  // Rigorous G: in H's eigenbasis γ⁺_i = (1 − ηλ_i)γ_i − ηλ_i ω_i with ω = βb + n and
  // 0 ≤ ηλ_i ≤ 1/2, a convex combination of γ_i and −ω_i, so |γ_t,i| ≤ max(|γ_0,i|, sup|ω_i|).
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(H);
  const MatrixXd V = eig.eigenvectors();
  const VectorXd gamma0 = V.transpose() * (H * u0);
  const MatrixXd VN = V.transpose() * N;
  double g2_bound = 0;
  for (Index i = 0; i < d; ++i) {
    double w_i = VN.row(i).cwiseAbs().sum();  // sup_ε |⟨v_i, Nε⟩|
    double b_i = 0;
    for (const VectorXd& b : in.bias) b_i = std::max(b_i, std::abs(V.col(i).dot(b)));
    w_i += in.beta * b_i;
    const double c = std::max(std::abs(gamma0(i)), w_i);
    g2_bound += c * c;
  }
  run.G_rigorous = std::sqrt(g2_bound);
  const bool noise_free = N.squaredNorm() == 0.0;
  run.G_observed = noise_free ? g_max : run.G_rigorous;
  BoundTerms& tm = run.terms;
  tm.eta = in.eta;
  tm.L = L;
  tm.beta = in.beta;
  tm.T = in.T;
  tm.G = run.G_rigorous;
  tm.b_mean = b_sum / in.T;
  tm.b2_mean = b2_sum / in.T;
  tm.sigma2 = in.sigma2;
  tm.chi = Chi(in.beta, in.sqrt_kappa, in.rho);
  tm.chi_plus = ChiPlus(in.beta, in.sqrt_kappa, in.rho);
  return run;
}

double B3LogUniform(Rng& rng, double lo, double hi) {
  return lo * std::exp(std::log(hi / lo) * rng.Uniform01());
}

VectorXd B3GaussianVector(Index d, Rng& rng) {
  VectorXd v(d);
  for (Index i = 0; i < d; ++i) v(i) = rng.Normal();
  return v;
}

MatrixXd GaussianMatrix(Index r, Index c, Rng& rng) {
  MatrixXd m(r, c);
  for (Index j = 0; j < c; ++j)
    for (Index i = 0; i < r; ++i) m(i, j) = rng.Normal();
  return m;
}

double DrawBetaD(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.1) return 0.0;
  if (u < 0.2) return 1.0;
  return rng.Uniform01();
}

double DrawRhoD(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.15) return -1.0;
  if (u < 0.3) return 1.0;
  return 2.0 * rng.Uniform01() - 1.0;
}

double DrawSqrtKappaD(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.1) return 0.0;
  if (u < 0.4) return 1.0 - B3LogUniform(rng, 1e-6, 1e-2);
  return rng.Uniform01() * (1.0 - 1e-6);
}

QuadInstance DrawQuadInstance(int orientation, B3NoiseKind kind, Rng& rng) {
  const Index d = UniformInt(rng, 1, 4);
  const double L = 0.5 + 3.5 * rng.Uniform01();
  VectorXd lambda(d);
  for (Index i = 0; i < d; ++i) lambda(i) = Bernoulli(rng, 0.25) ? 0.0 : L * rng.Uniform01();
  lambda(UniformInt(rng, 0, static_cast<int>(d) - 1)) = L;  // λ_max(H) = L exactly
  const VectorXd theta_star = B3GaussianVector(d, rng);
  QuadInstance in(orientation, kind, QuadraticWithSpectrum(lambda, theta_star, rng));
  in.eta = (Bernoulli(rng, 0.5) ? 1.0 : rng.Uniform01()) / (2.0 * L);
  if (in.eta <= 0) in.eta = 1.0 / (2.0 * L);
  in.beta = DrawBetaD(rng);
  in.T = Bernoulli(rng, 0.25) ? UniformInt(rng, 1, 5)
                              : static_cast<int>(std::lround(B3LogUniform(rng, 1.0, 200.0)));
  in.sqrt_kappa = DrawSqrtKappaD(rng);
  in.rho = DrawRhoD(rng);
  const double noise_scale = B3LogUniform(rng, 1e-2, 3.0);
  // Bias b_t = B_t u_t: none, constant, or varying, in a fixed or a varying direction.
  const int bias_mode = UniformInt(rng, 0, 2);
  const double B = B3LogUniform(rng, 1e-3, 2.0);
  const VectorXd fixed_dir = B3GaussianVector(d, rng).normalized();
  in.bias.assign(in.T, VectorXd::Zero(d));
  for (int t = 0; t < in.T && bias_mode > 0; ++t) {
    const double Bt = bias_mode == 1 ? B : B * rng.Uniform01();
    in.bias[t] = Bt * (Bernoulli(rng, 0.5) ? fixed_dir : B3GaussianVector(d, rng).normalized());
  }
  in.M_xi = MatrixXd::Zero(d, 2 * d);
  in.M_zeta = MatrixXd::Zero(d, 2 * d);
  const double rho_perp = std::sqrt(std::max(0.0, 1.0 - in.rho * in.rho));
  switch (kind) {
    case B3NoiseKind::kNone:
      in.sigma2 = 0.0;  // ξ = ζ = 0: (A2) holds with σ² = 0, any κ, ρ vacuous
      break;
    case B3NoiseKind::kEqualities: {
      // ξ = QDε₁, ζ = √κ QD(ρε₁ + √(1−ρ²)ε₂): E‖ξ‖² = σ², E‖ζ‖² = κσ², E⟨ξ,ζ⟩ = ρ√κσ².
      VectorXd p(d);
      for (Index i = 0; i < d; ++i) p(i) = noise_scale * rng.Uniform01();
      if (Bernoulli(rng, 0.5)) p.setConstant(noise_scale);
      const MatrixXd Q = Bernoulli(rng, 0.5)
                             ? MatrixXd::Identity(d, d)
                             : MatrixXd(GaussianMatrix(d, d, rng).householderQr().householderQ());
      const MatrixXd X = Q * p.asDiagonal();
      in.M_xi.leftCols(d) = X;
      in.M_zeta.leftCols(d) = in.sqrt_kappa * in.rho * X;
      in.M_zeta.rightCols(d) = in.sqrt_kappa * rho_perp * X;
      in.sigma2 = X.squaredNorm();
      break;
    }
    case B3NoiseKind::kVectorBounds: {
      // General (ξ, ζ) = (Xε₁, Yε₁ + Zε₂), σ² ≥ E‖ξ‖², κσ² ≥ E‖ζ‖², ρ = E⟨ξ,ζ⟩/√(E‖ξ‖²E‖ζ‖²).
      MatrixXd X = noise_scale * GaussianMatrix(d, d, rng);
      MatrixXd Y = GaussianMatrix(d, d, rng), Z = GaussianMatrix(d, d, rng);
      const int shape = UniformInt(rng, 0, 3);
      if (shape == 1) {
        Y = -X;  // ρ = −1
        Z.setZero();
      } else if (shape == 2) {
        Y = X;  // ρ = +1
        Z.setZero();
      } else if (shape == 3) {
        X = noise_scale * B3GaussianVector(d, rng) *
            B3GaussianVector(d, rng).transpose();  // rank one
      }
      const double a = X.squaredNorm();                                            // E‖ξ‖²
      in.sigma2 = a / (Bernoulli(rng, 0.4) ? 1.0 : B3LogUniform(rng, 1e-3, 1.0));  // σ² ≥ E‖ξ‖²
      const double b_target = in.sigma2 * in.sqrt_kappa * in.sqrt_kappa *
                              (Bernoulli(rng, 0.4) ? 1.0 : rng.Uniform01());  // E‖ζ‖² ≤ κσ²
      const double yz = Y.squaredNorm() + Z.squaredNorm();
      const double scale = yz > 0 ? std::sqrt(b_target / yz) : 0.0;
      Y *= scale;
      Z *= scale;
      in.M_xi.leftCols(d) = X;
      in.M_zeta.leftCols(d) = Y;
      in.M_zeta.rightCols(d) = Z;
      const double b = Y.squaredNorm() + Z.squaredNorm();  // E‖ζ‖²
      const double c = (X.transpose() * Y).trace();        // E⟨ξ, ζ⟩ = tr(XᵀY)
      in.rho = (a > 0 && b > 0) ? std::clamp(c / std::sqrt(a * b), -1.0, 1.0) : 0.0;
      break;
    }
    case B3NoiseKind::kCoordinatewise: {
      // ξ = D₁ε₁, ζ = D₂(ρε₁ + √(1−ρ²)ε₂): Corr(ξ_j, ζ_j) = ρ, Σ D₁² = σ², Σ D₂² = κσ².
      VectorXd p(d), q(d);
      for (Index i = 0; i < d; ++i) {
        p(i) = 1e-3 + rng.Uniform01();
        q(i) = 1e-3 + rng.Uniform01();
      }
      p *= noise_scale;
      in.sigma2 = p.squaredNorm();
      q *= std::sqrt(in.sigma2) * in.sqrt_kappa / q.norm();
      in.M_xi.leftCols(d) = p.asDiagonal();
      in.M_zeta.leftCols(d) = (in.rho * q).asDiagonal();
      in.M_zeta.rightCols(d) = (rho_perp * q).asDiagonal();
      break;
    }
  }
  // θ₀ − θ*: scaled to the noise level sometimes, so that E‖g_t‖² is near-stationary.
  in.theta0 = theta_star + B3LogUniform(rng, 1e-3, 10.0) * B3GaussianVector(d, rng).normalized();
  return in;
}

// ------------------------------------------------------------------------------------------------
// Noise-free runs on non-quadratic objectives: logistic (fixture) and Huber.

// J(θ) = sign · Σ_j h(θ_j), h(x) = x²/2 (|x| ≤ 1), |x| − 1/2 (|x| > 1): L = 1 (two-sided),
// ‖∇J‖ ≤ √d everywhere. sign = +1: convex, inf J = 0, sup J = ∞; sign = −1: concave, sup J = 0.
class HuberObjective final : public SmoothObjective {
 public:
  HuberObjective(Index d, double sign) : d_(d), sign_(sign) {}
  Index dim() const override { return d_; }
  double Value(const VectorXd& theta) const override {
    double v = 0;
    for (Index j = 0; j < d_; ++j) {
      const double a = std::abs(theta(j));
      v += a <= 1.0 ? 0.5 * a * a : a - 0.5;
    }
    return sign_ * v;
  }
  VectorXd Gradient(const VectorXd& theta) const override {
    return sign_ * theta.cwiseMax(-1.0).cwiseMin(1.0);
  }
  MatrixXd Hessian(const VectorXd& theta) const override {
    VectorXd h(d_);
    for (Index j = 0; j < d_; ++j) h(j) = std::abs(theta(j)) <= 1.0 ? sign_ : 0.0;
    return h.asDiagonal();
  }
  double SmoothnessConstant() const override { return 1.0; }

 private:
  Index d_;
  double sign_;
};

enum class BiasRule { kNone, kOpposeGradient, kFixedDirection };

struct DetInstance {
  int orientation = 1;  // +1: ascent θ + η d on J; −1: descent θ − η d on F := −J
  double eta = 0, beta = 0, B = 0;
  int T = 1;
  BiasRule rule = BiasRule::kNone;
  VectorXd theta0, fixed_dir;
};

struct DetRun {
  double lhs = 0;         // min_{t<T} ‖g_t‖² (g = gradient of the objective being optimised)
  double G_observed = 0;  // max_{t<T} ‖g_t‖
  double j0 = 0;          // J(θ₀)
  BoundTerms terms;       // σ = 0; G left to the caller
};

DetRun RunDeterministic(const SmoothObjective& J, const DetInstance& in) {
  DetRun run;
  const double s = in.orientation;
  VectorXd theta = in.theta0;
  run.j0 = J.Value(theta);
  run.lhs = std::numeric_limits<double>::infinity();
  double b_sum = 0, b2_sum = 0;
  for (int t = 0; t < in.T; ++t) {
    const VectorXd g = s * J.Gradient(theta);  // ∇J (ascent) or ∇F = −∇J (descent on F)
    run.lhs = std::min(run.lhs, g.squaredNorm());
    run.G_observed = std::max(run.G_observed, g.norm());
    VectorXd b = VectorXd::Zero(g.size());
    if (in.rule == BiasRule::kOpposeGradient && g.norm() > 0) b = -in.B * g.normalized();
    if (in.rule == BiasRule::kFixedDirection) b = in.B * in.fixed_dir;
    b_sum += b.norm();
    b2_sum += b.squaredNorm();
    theta += s * in.eta * (g + in.beta * b);  // θ ± η d_t, d_t = g_t + βb_t (σ = 0)
  }
  BoundTerms& tm = run.terms;
  tm.eta = in.eta;
  tm.L = J.SmoothnessConstant();
  tm.beta = in.beta;
  tm.T = in.T;
  tm.b_mean = b_sum / in.T;
  tm.b2_mean = b2_sum / in.T;
  return run;
}

DetInstance DrawDetInstance(int orientation, Index d, double L, Rng& rng) {
  DetInstance in;
  in.orientation = orientation;
  in.eta = (Bernoulli(rng, 0.5) ? 1.0 : std::max(1e-3, rng.Uniform01())) / (2.0 * L);
  in.beta = DrawBetaD(rng);
  in.T = Bernoulli(rng, 0.25) ? UniformInt(rng, 1, 5)
                              : static_cast<int>(std::lround(B3LogUniform(rng, 1.0, 150.0)));
  in.rule = static_cast<BiasRule>(UniformInt(rng, 0, 2));
  in.B = B3LogUniform(rng, 1e-3, 1.0);
  in.fixed_dir = B3GaussianVector(d, rng).normalized();
  return in;
}

// ------------------------------------------------------------------------------------------------
// Exact families (rational arithmetic) for the refuted readings.

// Diagonal quadratic, no bias: coordinates j with curvature λ_j, noise n_t,j of variance V_j,
// independent across coordinates and steps. E u_t = (1 − ηλ)^t u₀, Var u_{t+1} = (1 − ηλ)² Var u_t
// + η²V, E g_t,j² = λ_j² (E u_t,j² ), the same for ascent on −½Σλu² and descent on ½Σλu².
struct ExactDiagRun {
  Rational lhs;      // min_{t<T} E‖g_t‖²
  Rational opt_gap;  // ½ Σ λ_j u₀,j²
};

ExactDiagRun RunDiagonalExact(const std::vector<Rational>& lambda,
                              const std::vector<Rational>& u0,
                              const std::vector<Rational>& var_n,
                              const Rational& eta,
                              int T) {
  ExactDiagRun run;
  std::vector<Rational> m = u0, v(u0.size(), Rational(0));
  run.opt_gap = 0;
  for (std::size_t j = 0; j < u0.size(); ++j) run.opt_gap += lambda[j] * u0[j] * u0[j] / 2;
  for (int t = 0; t < T; ++t) {
    Rational e(0);
    for (std::size_t j = 0; j < u0.size(); ++j)
      e += lambda[j] * lambda[j] * (m[j] * m[j] + v[j]);  // E g_t,j² = λ²(m² + v)
    if (t == 0 || e < run.lhs) run.lhs = e;
    for (std::size_t j = 0; j < u0.size(); ++j) {
      const Rational a = 1 - eta * lambda[j];  // 1 − ηλ_j
      m[j] = a * m[j];
      v[j] = a * a * v[j] + eta * eta * var_n[j];
    }
  }
  return run;
}

struct ExactCase {
  nlohmann::json values;
  Rational lhs, rhs;
  std::string note;
};

struct ExactSearch {
  int n = 0, violations = 0;
  std::optional<ExactCase> worst;  // largest lhs − rhs
  void Add(ExactCase c) {
    ++n;
    const Rational excess = c.lhs - c.rhs;
    if (excess > Exact(kExactTol)) ++violations;
    if (!worst || excess > worst->lhs - worst->rhs) worst = std::move(c);
  }
  bool Refutes() const { return worst && worst->lhs - worst->rhs > Exact(kExactTol); }
  std::optional<Witness> ToWitness() const {
    if (!Refutes()) return std::nullopt;
    return Witness{worst->values, ToDouble(worst->lhs), ToDouble(worst->rhs), "<=", worst->note};
  }
};

// R1 exact: 1-D concave quadratic J = −½λu², ascent, J* = sup J = 0, B = 0, Rademacher noise
// ξ = s_ξε, ζ = s_ζ(ρε + ρ'ε'), ρ ∈ {−1, 0, 1} (ρ' ∈ {0, 1}: rational), σ² = s_ξ², κσ² = s_ζ².
ExactCase ExactR1Case(Rng& rng) {
  const double lambdas[3] = {0.5, 1.0, 2.0};
  const double lam = lambdas[UniformInt(rng, 0, 2)];
  const double eta = DyadicUniform(rng, 1.0 / 64, 1.0, 10) / (2 * lam);  // ≤ 1/(2L), L = λ
  const double u0 = DyadicUniform(rng, -2.0, 2.0, 12);
  const double beta = DyadicUniform(rng, 0.0, 1.0, 10);
  const double sk = DyadicUniform(rng, 0.0, 0.9375, 10);  // √κ < 1
  const double rho = static_cast<double>(UniformInt(rng, -1, 1));
  const double s_xi = Bernoulli(rng, 0.5) ? 0.0 : DyadicUniform(rng, 0.0, 1.0, 10);
  const int T = UniformInt(rng, 1, 20);
  const Rational L = Exact(lam), e = Exact(eta), b = Exact(beta), r = Exact(sk), p = Exact(rho);
  const Rational sx = Exact(s_xi), sz = r * sx;  // tight: σ² = s_ξ², E ζ² = κσ²
  const Rational var_n = FusedNoiseVariance(b, sx * sx, sz * sz, p * sx * sz);
  const ExactDiagRun run = RunDiagonalExact({L}, {Exact(u0)}, {var_n}, e, T);
  const Rational sigma2 = sx * sx;
  // (18): 2(J(θ₀) − J*)/(ηT) + L η χ σ² with J(θ₀) − sup J = −½λu₀² (B = 0).
  ExactCase c;
  c.lhs = run.lhs;
  c.rhs = 2 * (-run.opt_gap) / (e * T) + L * e * Chi(b, r, p) * sigma2;
  c.values = {{"objective", "J(theta) = -lambda/2 theta^2 (theta* = 0), ascent theta + eta d"},
              {"lambda", lam},
              {"L", lam},
              {"eta", eta},
              {"theta0", u0},
              {"T", T},
              {"beta_mix", beta},
              {"sqrt_kappa", sk},
              {"rho_corr", rho},
              {"std_xi", s_xi},
              {"std_zeta", ToDouble(sz)},
              {"sigma2_noise", ToDouble(sigma2)},
              {"B", 0.0},
              {"G", std::abs(lam * u0) + ToDouble(sx + sz)},
              {"J_star", 0.0},
              {"J_theta0", ToDouble(-run.opt_gap)}};
  c.note =
      "R1: lhs = min_t E g_t^2 (exact: E u_t = (1-eta lambda)^t theta0, Var u_{t+1} = (1-eta "
      "lambda)^2 Var u_t + eta^2 Var n, n = (1-beta) xi + beta zeta, xi = std_xi e, zeta = "
      "std_zeta (rho e + sqrt(1-rho^2) e'), e, e' Rademacher); rhs = 2(J(theta0) - J*)/(eta T) + "
      "L eta chi sigma2 with J* = sup J = 0 (B = 0, so G does not enter)";
  return c;
}

// R2 exact: 1-D Huber J = h(θ) (convex, inf J = 0), ascent, σ = B = 0: θ_{t+1} = θ_t + η h'(θ_t).
ExactCase ExactR2Case(Rng& rng) {
  const double theta0 = DyadicUniform(rng, -1.0, 1.0, 12);
  const double eta = DyadicUniform(rng, 1.0 / 64, 0.5, 10);  // ≤ 1/(2L), L = 1
  const int T = UniformInt(rng, 1, 20);
  const Rational e = Exact(eta);
  Rational theta = Exact(theta0), lhs(0);
  const auto h = [](const Rational& x) {  // h(x) = x²/2 or |x| − 1/2
    const Rational a = x < 0 ? Rational(-x) : x;
    return a <= 1 ? Rational(a * a / 2) : Rational(a - Rational(1, 2));
  };
  const auto dh = [](const Rational& x) {  // h'(x) = clamp(x, −1, 1)
    return x > 1 ? Rational(1) : (x < -1 ? Rational(-1) : x);
  };
  const Rational j0 = h(theta);
  for (int t = 0; t < T; ++t) {
    const Rational g = dh(theta);
    if (t == 0 || g * g < lhs) lhs = g * g;
    theta += e * g;  // ascent, d_t = g_t
  }
  ExactCase c;
  c.lhs = lhs;
  c.rhs = 2 * (j0 - 0) / (e * T);  // J* = inf J = 0; σ = B = 0
  c.values = {{"objective",
               "J(theta) = theta^2/2 (|theta| <= 1), |theta| - 1/2 (else): L = 1, |J'| <= 1 = G, "
               "inf J = 0; ascent theta + eta J'(theta)"},
              {"theta0", theta0},
              {"eta", eta},
              {"T", T},
              {"L", 1.0},
              {"G", 1.0},
              {"J_star", 0.0},
              {"J_theta0", ToDouble(j0)},
              {"sigma2_noise", 0.0},
              {"B", 0.0},
              {"beta_mix", 0.0}};
  c.note = "R2: lhs = min_t |J'(theta_t)|^2 (exact); rhs = 2(J(theta0) - J*)/(eta T), J* = inf J";
  return c;
}

// R3b exact: 1-D F = ½u² (L = 1), descent, η = 1/2, B = 0, ρ = −1 (ζ = −(s_ζ/s_ξ)ξ), (A2)'s bounds
// with E ζ² = κσ² tight and E ξ² = s_ξ² ≤ σ² = 1 small: the noise-dominated regime.
ExactCase ExactR3bCase(Rng& rng) {
  const double beta = DyadicUniform(rng, 0.25, 0.75, 10);
  const double sk = DyadicUniform(rng, 0.5, 0.9375, 10);
  const double s_xi = DyadicUniform(rng, 0.0625, 0.5, 10);
  const double rho = Bernoulli(rng, 0.5) ? -1.0 : DyadicUniform(rng, -1.0, -0.5, 10);
  const double u0 = DyadicUniform(rng, 0.0625, 0.5, 10);
  const int T = UniformInt(rng, 4, 10);
  const Rational b = Exact(beta), r = Exact(sk), sx = Exact(s_xi), p = Exact(rho);
  const Rational sz = r;  // E ζ² = κσ², σ² = 1
  const Rational var_n = FusedNoiseVariance(b, sx * sx, sz * sz, p * sx * sz);
  const Rational eta(1, 2);
  const ExactDiagRun run = RunDiagonalExact({Rational(1)}, {Exact(u0)}, {var_n}, eta, T);
  ExactCase c;
  c.lhs = run.lhs;
  c.rhs = 2 * run.opt_gap / (eta * T) + eta * Chi(b, r, p) * 1;  // L = 1, σ² = 1, B = 0
  c.values = {{"objective", "F(theta) = theta^2/2 minimised (theta* = 0), descent theta - eta d"},
              {"L", 1.0},
              {"eta", 0.5},
              {"theta0", u0},
              {"T", T},
              {"beta_mix", beta},
              {"sqrt_kappa", sk},
              {"rho_corr", rho},
              {"sigma2_noise", 1.0},
              {"std_xi", s_xi},
              {"std_zeta", sk},
              {"B", 0.0},
              {"J_star", 0.0},
              {"J_theta0", ToDouble(run.opt_gap)}};
  c.note =
      "R3b: lhs = min_t E g_t^2 (exact moment recursion; noise xi = std_xi e, zeta = std_zeta "
      "(rho e + sqrt(1-rho^2) e'), e, e' Rademacher, so E xi^2 = std_xi^2 <= sigma2 = 1 and E "
      "zeta^2 = kappa sigma2); rhs = 2(F(theta0) - inf F)/(eta T) + L eta chi sigma2 (B = 0)";
  return c;
}

// R3c exact: d = 2, F = ½‖u‖² (L = 1), descent, η = 1/2, B = 0, ρ = −1 coordinatewise, std ξ =
// (cos φ₁, sin φ₁), std ζ = √κ (cos φ₂, sin φ₂): E‖ξ‖² = σ² = 1, E‖ζ‖² = κσ² (equalities).
ExactCase ExactR3cCase(Rng& rng) {
  const double beta = DyadicUniform(rng, 0.25, 0.75, 10);
  const double sk = DyadicUniform(rng, 0.5, 0.9375, 10);
  const double t_xi = DyadicUniform(rng, 1.0 / 64, 0.25, 10);
  const double t_zeta = DyadicUniform(rng, 0.75, 63.0 / 64, 10);
  const double u0 = DyadicUniform(rng, 0.0625, 0.5, 10);
  const int T = UniformInt(rng, 4, 8);
  const Rational b = Exact(beta), r = Exact(sk), p(-1);
  const auto dx = UnitCircleRational(Exact(t_xi)), dz = UnitCircleRational(Exact(t_zeta));
  const Rational sx[2] = {dx.cos_phi, dx.sin_phi};
  const Rational sz[2] = {r * dz.cos_phi, r * dz.sin_phi};
  std::vector<Rational> var_n(2);
  for (int j = 0; j < 2; ++j)
    var_n[j] = FusedNoiseVariance(b, sx[j] * sx[j], sz[j] * sz[j], p * sx[j] * sz[j]);
  const Rational eta(1, 2);
  const ExactDiagRun run =
      RunDiagonalExact({Rational(1), Rational(1)}, {Exact(u0), Exact(u0)}, var_n, eta, T);
  ExactCase c;
  c.lhs = run.lhs;
  c.rhs = 2 * run.opt_gap / (eta * T) + eta * Chi(b, r, p) * 1;
  c.values = {{"objective", "F(theta) = |theta|^2/2 minimised in R^2, descent theta - eta d"},
              {"L", 1.0},
              {"eta", 0.5},
              {"theta0", {u0, u0}},
              {"T", T},
              {"beta_mix", beta},
              {"sqrt_kappa", sk},
              {"rho_corr", -1.0},
              {"sigma2_noise", 1.0},
              {"t_xi", t_xi},
              {"t_zeta", t_zeta},
              {"std_xi", {ToDouble(sx[0]), ToDouble(sx[1])}},
              {"std_zeta", {ToDouble(sz[0]), ToDouble(sz[1])}},
              {"B", 0.0}};
  c.note =
      "R3c: std_xi = ((1-t_xi^2), 2 t_xi)/(1+t_xi^2), std_zeta = sqrt_kappa ((1-t_zeta^2), 2 "
      "t_zeta)/(1+t_zeta^2), zeta_j = -(std_zeta_j/std_xi_j) xi_j (Corr_j = -1), xi_j = std_xi_j "
      "e_j, e Rademacher; lhs = min_t E|g_t|^2 (exact); rhs = 2(F(theta0) - inf F)/(eta T) + L "
      "eta chi sigma2";
  return c;
}

// R5 exact: 1-D J = −½u² (two-sided L = 1) ascent with η ∈ [1, 2]: the paper's one-sided (A1)
// holds for J with every L' > 0 (J is concave), and η ≤ 1/(2L') for L' = 1/(2η). |1 − η| ≤ 1, so
// ‖g_t‖ ≤ ‖g_0‖ = G for all t. σ = B = 0. Bound of R4 with L'.
ExactCase ExactR5Case(Rng& rng) {
  const double eta = DyadicUniform(rng, 1.0, 2.0, 10);
  const double u0 = DyadicUniform(rng, 0.125, 2.0, 10);
  const int T = UniformInt(rng, 1, 20);
  const Rational e = Exact(eta);
  const ExactDiagRun run = RunDiagonalExact({Rational(1)}, {Exact(u0)}, {Rational(0)}, e, T);
  ExactCase c;
  c.lhs = run.lhs;
  c.rhs = 2 * run.opt_gap / (e * T);  // 2(J* − J(θ₀))/(ηT), σ = B = 0
  c.values = {{"objective", "J(theta) = -theta^2/2 maximised, ascent theta + eta d"},
              {"eta", eta},
              {"L_one_sided", ToDouble(1 / (2 * e))},
              {"L_two_sided", 1.0},
              {"theta0", u0},
              {"T", T},
              {"sigma2_noise", 0.0},
              {"B", 0.0},
              {"G", u0},
              {"J_star", 0.0},
              {"J_theta0", ToDouble(-run.opt_gap)}};
  c.note =
      "R5: lhs = min_t |g_t|^2, g_t = -(1-eta)^t theta0 (exact); rhs = 2(J* - J(theta0))/(eta T); "
      "eta = 1/(2 L_one_sided) meets eta <= 1/(2L) for the one-sided (A1) constant, but exceeds "
      "1/(2 L_two_sided)";
  return c;
}

template <class Draw>
ExactSearch SearchExact(int n, Rng& rng, Draw draw) {
  ExactSearch search;
  for (int i = 0; i < n; ++i) search.Add(draw(rng));
  return search;
}

std::string Ratio(double x) {
  return std::isfinite(x) ? fmt::format("{:.4g}", x) : std::string("n/a");
}

ReadingReport Refutable(std::string name,
                        const ExactSearch& exact,
                        const Tally& broad,
                        const std::string& broad_what) {
  ReadingReport r;
  r.name = std::move(name);
  r.verdict = exact.Refutes() ? Verdict::kRefuted : Verdict::kHolds;
  r.counterexample = exact.ToWitness();
  r.evidence = fmt::format(
      "exact: {}/{} dyadic instances violate (18), worst lhs - rhs = {:.6g}; {}: {}/{} violate "
      "(max lhs/rhs {})",
      exact.violations, exact.n, exact.worst ? ToDouble(exact.worst->lhs - exact.worst->rhs) : 0.0,
      broad_what, broad.violations, broad.n, Ratio(broad.max_ratio));
  return r;
}

ReadingReport Holding(std::string name, const Tally& tally, const std::string& what) {
  ReadingReport r;
  r.name = std::move(name);
  r.verdict = tally.violations == 0 ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format("{}: {}/{} violate (relative tolerance 1e-9); max lhs/rhs = {}", what,
                           tally.violations, tally.n, Ratio(tally.max_ratio));
  return r;
}

ClaimReport AuditB3(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kB3);
  const int n_quad = ctx.Cases(2000, 20000);  // per orientation
  const int n_det = ctx.Cases(200, 2000);     // per objective family and orientation
  const int n_exact = ctx.Cases(600, 6000);   // per exact family

  ClaimReport report;
  report.id = "B.3";
  report.title = "Theorem B.3: convergence to a noise/bias neighborhood";
  report.statement =
      "Under (A1)-(A2) and update theta_{t+1} = theta_t + eta d_t, if eta <= 1/(2L), then "
      "min_{0<=t<=T-1} E[|g_t|^2] <= 2(J(theta_0) - J*)/(eta T) + 2 beta G Bbar_T + L eta "
      "(chibar_T sigma^2 + 2 beta^2 Bbar2_T) (18), Bbar_T = (1/T) sum B_t, Bbar2_T = (1/T) sum "
      "B_t^2, chibar_T = (1/T) sum chi_t(beta, kappa, rho_t) <= 1.";
  report.tests = {"properties/b3_convergence_prop.cc", "tests/theory/claim_b3_test.cc"};

  // --- broad families (double) -----------------------------------------------------------------
  Tally r1_broad, r2_broad, r3a, r3b_broad, r3c_broad, r4;
  const B3NoiseKind kinds[4] = {B3NoiseKind::kNone, B3NoiseKind::kEqualities,
                                B3NoiseKind::kVectorBounds, B3NoiseKind::kCoordinatewise};
  for (int orientation : {+1, -1}) {
    for (int i = 0; i < n_quad; ++i) {
      const B3NoiseKind kind = kinds[i % 4];
      const QuadInstance in = DrawQuadInstance(orientation, kind, rng);
      const QuadRun run = RunQuadratic(in);
      BoundTerms tight = run.terms;  // smallest admissible G (holding readings)
      tight.G = run.G_observed;
      if (orientation > 0) {
        // R1: J(θ₀) − sup J = −gap (refutation role: rigorous G).
        r1_broad.Add(run.lhs, run.terms.Rhs(-run.opt_gap, false));
        r4.Add(run.lhs, tight.Rhs(run.opt_gap, true));
      } else {
        if (kind == B3NoiseKind::kNone || kind == B3NoiseKind::kEqualities)
          r3a.Add(run.lhs, tight.Rhs(run.opt_gap, false));
        if (kind != B3NoiseKind::kCoordinatewise)
          r3b_broad.Add(run.lhs, run.terms.Rhs(run.opt_gap, false));
        else
          r3c_broad.Add(run.lhs, run.terms.Rhs(run.opt_gap, false));
        r4.Add(run.lhs, tight.Rhs(run.opt_gap, true));
      }
    }
  }
  // Logistic (fixture), noise-free, ascent on J and descent on −J.
  for (int orientation : {+1, -1}) {
    for (int i = 0; i < n_det; ++i) {
      const Index d = UniformInt(rng, 1, 4);
      const Index n = UniformInt(rng, 5, 40);
      const double l2 = B3LogUniform(rng, 1e-2, 1.0);
      const LogisticObjective J(SyntheticLogisticData(n, d, rng), l2);
      // J* = sup J by Newton. Unconverged (‖∇J‖ > 1e-12 at round-off), opt.value is still J at a
      // point, a lower bound of sup J: that shrinks R4's gap J* − J(θ₀) (stricter) and raises
      // R1's J(θ₀) − J* (more lenient), so it never helps a reading pass or fail wrongly.
      const MaximiseResult opt = NewtonMaximise(J, VectorXd::Zero(d));
      DetInstance in = DrawDetInstance(orientation, d, J.SmoothnessConstant(), rng);
      in.theta0 = opt.theta + B3LogUniform(rng, 0.05, 5.0) * B3GaussianVector(d, rng).normalized();
      const DetRun run = RunDeterministic(J, in);
      const double opt_gap = opt.value - run.j0;  // sup J − J(θ₀) = F(θ₀) − inf F
      // Rigorous G: ‖θ_t‖ ≤ max(‖θ₀‖, (H + βB)/ℓ₂) with H = (1/n)Σ‖x_i‖ ≥ ‖∇ loss‖.
      double h_max = 0;
      for (Index k = 0; k < n; ++k) h_max += J.data().X.row(k).norm();
      h_max /= static_cast<double>(n);
      const double bias_norm = in.rule == BiasRule::kNone ? 0.0 : in.B;
      BoundTerms rigid = run.terms, tight = run.terms;
      rigid.G = h_max + l2 * std::max(in.theta0.norm(), (h_max + in.beta * bias_norm) / l2);
      tight.G = run.G_observed;
      if (orientation > 0) {
        r1_broad.Add(run.lhs, rigid.Rhs(-opt_gap, false));
      } else {
        r3a.Add(run.lhs, tight.Rhs(opt_gap, false));
      }
      r4.Add(run.lhs, tight.Rhs(opt_gap, true));
    }
  }
  // Huber, noise-free: ascent on the convex h (R2), descent on it and ascent on −h (R3a, R4).
  for (int family = 0; family < 3; ++family) {
    for (int i = 0; i < n_det; ++i) {
      const Index d = UniformInt(rng, 1, 3);
      // 0: ascent on J = h (R2); 1: descent on F = −J = h; 2: ascent on J = −h.
      const int orientation = family == 1 ? -1 : +1;
      const HuberObjective J(d, family == 0 ? 1.0 : -1.0);
      DetInstance in = DrawDetInstance(orientation, d, 1.0, rng);
      in.theta0 = VectorXd(d);
      for (Index j = 0; j < d; ++j) in.theta0(j) = 6.0 * rng.Uniform01() - 3.0;
      const DetRun run = RunDeterministic(J, in);
      BoundTerms rigid = run.terms, tight = run.terms;
      rigid.G = std::sqrt(static_cast<double>(d));  // ‖∇h‖ ≤ √d everywhere
      tight.G = run.G_observed;
      const double h0 = std::abs(run.j0);  // h(θ₀) ≥ 0
      if (family == 0) {
        r2_broad.Add(run.lhs, rigid.Rhs(h0 - 0.0, false));  // J(θ₀) − inf J
      } else {
        // Descent on h or ascent on −h: optimality gap h(θ₀) − 0.
        r3a.Add(run.lhs, tight.Rhs(h0, false));
        r4.Add(run.lhs, tight.Rhs(h0, true));
      }
    }
  }

  // --- exact families
  // -----------------------------------------------------------------------------
  const ExactSearch r1_exact = SearchExact(n_exact, rng, ExactR1Case);
  const ExactSearch r2_exact = SearchExact(n_exact, rng, ExactR2Case);
  const ExactSearch r3b_exact = SearchExact(n_exact, rng, ExactR3bCase);
  const ExactSearch r3c_exact = SearchExact(n_exact, rng, ExactR3cCase);
  const ExactSearch r5_exact = SearchExact(n_exact, rng, ExactR5Case);
  // The corrected bound (χ⁺) on the R3b/R3c witnesses' families, exactly.
  int r4_exact_n = 0, r4_exact_fail = 0;
  {
    Rng replay(ctx.seed + claim_seed::kB3 + 1);
    for (int i = 0; i < n_exact; ++i) {
      for (int which = 0; which < 2; ++which) {
        const ExactCase c = which == 0 ? ExactR3bCase(replay) : ExactR3cCase(replay);
        const Rational b = Exact(c.values["beta_mix"].get<double>());
        const Rational r = Exact(c.values["sqrt_kappa"].get<double>());
        const Rational p = Exact(c.values["rho_corr"].get<double>());
        // rhs with χ⁺ in place of χ (L = 1, η = 1/2, σ² = 1): add ½(χ⁺ − χ).
        const Rational rhs_plus = c.rhs + Rational(1, 2) * (ChiPlus(b, r, p) - Chi(b, r, p));
        ++r4_exact_n;
        if (c.lhs > rhs_plus) ++r4_exact_fail;
      }
    }
  }

  ReadingReport rd1 = Refutable("R1: as written, J* = sup J (J maximised), ascent theta + eta d",
                                r1_exact, r1_broad, "quadratic + logistic ascent (double)");
  ReadingReport rd2 =
      Refutable("R2: as written, J* = inf J (as the proof's J(theta_T) >= J* needs), ascent",
                r2_exact, r2_broad, "Huber ascent, d <= 3 (double)");
  ReadingReport rd3a = Holding(
      "R3a: the proof's descent theta - eta d, J minimised, J* = inf J, (A2) with equalities", r3a,
      "quadratic (exact moments) + logistic + Huber descent");
  ReadingReport rd3b = Refutable("R3b: descent, (A2) as written (bounds), vector correlation",
                                 r3b_exact, r3b_broad, "quadratic descent, bounds (double)");
  ReadingReport rd3c = Refutable(
      "R3c: descent, (A2) equalities with coordinatewise correlation, anisotropic (d = 2)",
      r3c_exact, r3c_broad, "quadratic descent, coordinatewise (double)");
  const Tally& r4_total = r4;
  ReadingReport rd4;
  rd4.name =
      "R4 (corrected): ascent on J maximised, J* = sup J, 2(J* - J(theta_0))/(eta T), chi+ in "
      "place of chi, two-sided L (= descent on -J)";
  rd4.verdict =
      (r4_total.violations == 0 && r4_exact_fail == 0) ? Verdict::kHolds : Verdict::kRefuted;
  rd4.evidence = fmt::format(
      "{}/{} broad instances (all noise families, both orientations, G = max_t |g_t| when "
      "noise-free) violate, max lhs/rhs = {}; {}/{} exact R3b/R3c instances violate",
      r4_total.violations, r4_total.n, Ratio(r4_total.max_ratio), r4_exact_fail, r4_exact_n);
  ReadingReport rd5;
  rd5.name =
      "R5: R4 with (A1) one-sided as the paper writes it (any concave J meets it for every L > 0)";
  rd5.verdict = r5_exact.Refutes() ? Verdict::kRefuted : Verdict::kHolds;
  rd5.counterexample = r5_exact.ToWitness();
  rd5.evidence = fmt::format(
      "exact: {}/{} dyadic instances violate, worst lhs - rhs = {:.6g}", r5_exact.violations,
      r5_exact.n, r5_exact.worst ? ToDouble(r5_exact.worst->lhs - r5_exact.worst->rhs) : 0.0);

  report.verdict =
      app_b::CombineReadings({rd1.verdict, rd2.verdict}, rd4.verdict == Verdict::kHolds);
  report.counterexample = rd1.counterexample ? rd1.counterexample : rd2.counterexample;
  if (report.verdict != Verdict::kHolds) {
    report.corrected_statement =
        "Let J be maximised (J* := sup J < inf) and L-smooth in the two-sided sense "
        "(|grad J(x) - grad J(y)| <= L|x - y|; the one-sided (A1) is not enough for ascent), "
        "|g_t| <= G, (A2). With theta_{t+1} = theta_t + eta d_t and eta <= 1/(2L): min_{t<T} "
        "E|g_t|^2 <= 2(J* - J(theta_0))/(eta T) + 2 beta G Bbar_T + L eta (chibar+_T sigma^2 + 2 "
        "beta^2 Bbar2_T), chi_t+ = (1-beta)^2 + beta^2 kappa + 2 beta (1-beta) max(rho_t, 0) "
        "sqrt(kappa) <= 1 (chi_t itself may be kept when (A2)'s variance bounds hold with "
        "equality, E<xi,zeta> = rho_t sqrt(kappa) sigma^2). Equivalently, the paper's proof is "
        "valid for descent theta_{t+1} = theta_t - eta d_t on a J to be minimised, J* = inf J, "
        "with chi+ in place of chi.";
  }
  report.readings = {rd1, rd2, rd3a, rd3b, rd3c, rd4, rd5};
  report.evidence = fmt::format(
      "R1 {} ({}/{} exact), R2 {} ({}/{} exact), R3a {} ({} runs), R3b {} ({}/{} exact), R3c {} "
      "({}/{} exact), corrected R4 {} ({} runs + {} exact, max lhs/rhs {}), R5 {}; quadratics "
      "by exact moment propagation",
      ToString(rd1.verdict), r1_exact.violations, r1_exact.n, ToString(rd2.verdict),
      r2_exact.violations, r2_exact.n, ToString(rd3a.verdict), r3a.n, ToString(rd3b.verdict),
      r3b_exact.violations, r3b_exact.n, ToString(rd3c.verdict), r3c_exact.violations, r3c_exact.n,
      ToString(rd4.verdict), r4_total.n, r4_exact_n, Ratio(r4_total.max_ratio),
      ToString(rd5.verdict));
  return report;
}

MNEMO_REGISTER_CLAIM("B.3", AuditB3);

}  // namespace
}  // namespace mnemo::theory
