#include "theory/tabular_mdp.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/errors.h"
#include "theory/matrix_checks.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void RequireTemperature(double temperature) {
  RequirePositive(temperature, "temperature");
}

// (E_P V)(s, a) = Σ_{s'} P(s'|s, a) V(s'), reshaped from the (S·A) vector P V to S × A.
MatrixXd ExpectNext(const TabularMdp& mdp, const VectorXd& V) {
  const VectorXd pv = mdp.P * V;  // (P V)(s·A + a) = Σ_{s'} P(s'|s, a) V(s')
  MatrixXd out(mdp.S, mdp.A);
  for (Index s = 0; s < mdp.S; ++s)
    for (Index a = 0; a < mdp.A; ++a) out(s, a) = pv(mdp.Row(s, a));
  return out;
}

// Σ_a π(a|s) X(s, a), per state.
VectorXd PolicyAverage(const MatrixXd& pi, const MatrixXd& X) {
  return pi.cwiseProduct(X).rowwise().sum();
}

// One row of Dirichlet(1, …, 1): i.i.d. E_i = −log(1 − U_i) ~ Exp(1), normalised.
void FillDirichletRow(Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row, Rng& rng) {
  double total = 0.0;
  for (Index j = 0; j < row.size(); ++j) {
    row(j) = -std::log1p(-rng.Uniform01());  // E_j ~ Exp(1); 1 − U ∈ (0, 1] so finite
    total += row(j);
  }
  // total > 0 unless every draw is exactly 0 (probability 2^{-53·n}); guard anyway.
  if (!(total > 0.0)) {
    row.setConstant(1.0 / static_cast<double>(row.size()));
    return;
  }
  row /= total;  // normalised exponentials are Dirichlet(1, …, 1)
}

}  // namespace

void TabularMdp::Validate() const {
  if (S < 1) ThrowInvalid("S", fmt::format("must be >= 1 (got {})", S));
  if (A < 1) ThrowInvalid("A", fmt::format("must be >= 1 (got {})", A));
  if (!std::isfinite(gamma) || !(gamma >= 0.0 && gamma < 1.0))
    ThrowInvalid("gamma", fmt::format("must be in [0, 1) (got {})", FormatNumber(gamma)));
  RequireShape(P, S * A, S, "P");
  RequireShape(r, S, A, "r");
  RequireFinite(r, "r");
  RequireAllNonNegative(P, "P");
  for (Index s = 0; s < S; ++s)
    for (Index a = 0; a < A; ++a) {
      const double total = P.row(Row(s, a)).sum();
      if (std::abs(total - 1.0) > 1e-9)
        ThrowInvalid("P", fmt::format("row P(.|s={}, a={}) must sum to 1 within 1e-9 (sums to {})",
                                      s, a, FormatNumber(total)));
    }
}

TabularMdp RandomTabularMdp(Index S, Index A, double gamma, Rng& rng) {
  TabularMdp mdp;
  mdp.S = S;
  mdp.A = A;
  mdp.gamma = gamma;
  if (S < 1) ThrowInvalid("S", fmt::format("must be >= 1 (got {})", S));
  if (A < 1) ThrowInvalid("A", fmt::format("must be >= 1 (got {})", A));
  mdp.P.resize(S * A, S);
  for (Index row = 0; row < S * A; ++row) FillDirichletRow(mdp.P.row(row), rng);  // P(·|s, a)
  mdp.r.resize(S, A);
  for (Index s = 0; s < S; ++s)
    for (Index a = 0; a < A; ++a) mdp.r(s, a) = rng.Uniform01();  // r(s, a) ~ U[0, 1)
  mdp.Validate();
  return mdp;
}

void ValidatePolicy(const TabularMdp& mdp, const MatrixXd& pi, const char* field) {
  RequireShape(pi, mdp.S, mdp.A, field);
  for (Index s = 0; s < mdp.S; ++s)
    RequireProbabilityVector(pi.row(s).transpose(), fmt::format("{}[{}]", field, s));
}

MatrixXd UniformPolicy(const TabularMdp& mdp) {
  mdp.Validate();
  return MatrixXd::Constant(mdp.S, mdp.A, 1.0 / static_cast<double>(mdp.A));  // π(a|s) = 1/A
}

MatrixXd RandomPolicy(const TabularMdp& mdp, Rng& rng) {
  mdp.Validate();
  MatrixXd pi(mdp.S, mdp.A);
  for (Index s = 0; s < mdp.S; ++s) FillDirichletRow(pi.row(s), rng);  // π(·|s) ~ Dir(1)
  return pi;
}

MatrixXd DeterministicPolicy(const TabularMdp& mdp, const Eigen::VectorXi& actions) {
  mdp.Validate();
  RequireSize(actions.size(), mdp.S, "actions");
  MatrixXd pi = MatrixXd::Zero(mdp.S, mdp.A);
  for (Index s = 0; s < mdp.S; ++s) {
    if (actions(s) < 0 || actions(s) >= mdp.A)
      ThrowInvalid("actions",
                   fmt::format("entry [{}] must be in [0, {}) (got {})", s, mdp.A, actions(s)));
    pi(s, actions(s)) = 1.0;  // π(a|s) = 1[a = actions(s)]
  }
  return pi;
}

MatrixXd PolicyTransition(const TabularMdp& mdp, const MatrixXd& pi) {
  mdp.Validate();
  ValidatePolicy(mdp, pi);
  MatrixXd P_pi = MatrixXd::Zero(mdp.S, mdp.S);
  for (Index s = 0; s < mdp.S; ++s)
    for (Index a = 0; a < mdp.A; ++a)
      P_pi.row(s) += pi(s, a) * mdp.P.row(mdp.Row(s, a));  // P_π(s, ·) = Σ_a π(a|s) P(·|s, a)
  return P_pi;
}

VectorXd PolicyReward(const TabularMdp& mdp, const MatrixXd& pi) {
  mdp.Validate();
  ValidatePolicy(mdp, pi);
  return PolicyAverage(pi, mdp.r);  // r_π(s) = Σ_a π(a|s) r(s, a)
}

VectorXd EvaluatePolicy(const TabularMdp& mdp, const MatrixXd& pi) {
  const MatrixXd P_pi = PolicyTransition(mdp, pi);
  const VectorXd r_pi = PolicyReward(mdp, pi);
  const MatrixXd system = MatrixXd::Identity(mdp.S, mdp.S) - mdp.gamma * P_pi;  // I − γ P_π
  // I − γ P_π is strictly row-diagonally dominant for γ < 1, hence invertible; LU is exact enough.
  const VectorXd V = system.partialPivLu().solve(r_pi);  // V^π = (I − γ P_π)^{-1} r_π
  MNEMO_CHECK(V.allFinite()) << "policy evaluation produced a non-finite value";
  return V;
}

MatrixXd EvaluatePolicyQ(const TabularMdp& mdp, const MatrixXd& pi) {
  return QFromV(mdp, EvaluatePolicy(mdp, pi));  // Q^π = r + γ P V^π
}

MatrixXd QFromV(const TabularMdp& mdp, const VectorXd& V) {
  mdp.Validate();
  RequireSize(V.size(), mdp.S, "V");
  RequireFinite(V, "V");
  return mdp.r + mdp.gamma * ExpectNext(mdp, V);  // Q(s, a) = r(s, a) + γ Σ P(s'|s, a) V(s')
}

double ExpectedReturn(const TabularMdp& mdp, const MatrixXd& pi, const VectorXd& mu0) {
  RequireSize(mu0.size(), mdp.S, "mu0");
  RequireProbabilityVector(mu0, "mu0");
  return mu0.dot(EvaluatePolicy(mdp, pi));  // J(π) = μ₀ᵀ V^π
}

VectorXd BellmanExpectationV(const TabularMdp& mdp, const MatrixXd& pi, const VectorXd& V) {
  RequireSize(V.size(), mdp.S, "V");
  RequireFinite(V, "V");
  return PolicyReward(mdp, pi) + mdp.gamma * PolicyTransition(mdp, pi) * V;  // T^π V = r_π + γP_πV
}

MatrixXd BellmanExpectationQ(const TabularMdp& mdp, const MatrixXd& pi, const MatrixXd& Q) {
  mdp.Validate();
  ValidatePolicy(mdp, pi);
  RequireShape(Q, mdp.S, mdp.A, "Q");
  RequireFinite(Q, "Q");
  const VectorXd V_next = PolicyAverage(pi, Q);        // V(s') = Σ_{a'} π(a'|s') Q(s', a')
  return mdp.r + mdp.gamma * ExpectNext(mdp, V_next);  // T^π Q = r + γ P V
}

VectorXd BellmanOptimalityV(const TabularMdp& mdp, const VectorXd& V) {
  return QFromV(mdp, V).rowwise().maxCoeff();  // (T* V)(s) = max_a [r + γ P V](s, a)
}

MatrixXd BellmanOptimalityQ(const TabularMdp& mdp, const MatrixXd& Q) {
  mdp.Validate();
  RequireShape(Q, mdp.S, mdp.A, "Q");
  RequireFinite(Q, "Q");
  const VectorXd V_next = Q.rowwise().maxCoeff();      // V(s') = max_{a'} Q(s', a')
  return mdp.r + mdp.gamma * ExpectNext(mdp, V_next);  // T* Q = r + γ P max Q
}

Eigen::VectorXi GreedyActions(const MatrixXd& Q) {
  RequireNonEmpty(Q.cols(), "Q");
  RequireFinite(Q, "Q");
  Eigen::VectorXi actions(Q.rows());
  for (Index s = 0; s < Q.rows(); ++s) {
    Index best = 0;
    for (Index a = 1; a < Q.cols(); ++a)
      if (Q(s, a) > Q(s, best)) best = a;  // strict: the lowest index wins ties
    actions(s) = static_cast<int>(best);
  }
  return actions;
}

MatrixXd GreedyPolicy(const MatrixXd& Q) {
  const Eigen::VectorXi actions = GreedyActions(Q);
  MatrixXd pi = MatrixXd::Zero(Q.rows(), Q.cols());
  for (Index s = 0; s < Q.rows(); ++s) pi(s, actions(s)) = 1.0;  // π(s) = argmax_a Q(s, a)
  return pi;
}

void DpOptions::Validate() const {
  RequirePositive(tol, "tol");
  if (max_iterations < 1)
    ThrowInvalid("max_iterations", fmt::format("must be >= 1 (got {})", max_iterations));
}

OptimalControlResult ValueIteration(const TabularMdp& mdp, const DpOptions& options) {
  mdp.Validate();
  options.Validate();
  const double gamma = mdp.gamma;
  OptimalControlResult result;
  VectorXd V = VectorXd::Zero(mdp.S);  // V_0 = 0
  double step_bound = std::numeric_limits<double>::infinity();
  for (int k = 0; k < options.max_iterations; ++k) {
    const VectorXd V_next = BellmanOptimalityV(mdp, V);          // V_{k+1} = T* V_k
    const double step = (V_next - V).lpNorm<Eigen::Infinity>();  // ‖V_{k+1} − V_k‖∞
    V = V_next;
    result.iterations = k + 1;
    // ‖V_{k+1} − V*‖∞ ≤ γ/(1−γ) ‖V_{k+1} − V_k‖∞ (contraction + triangle inequality).
    step_bound = gamma / (1.0 - gamma) * step;
    if (step_bound <= options.tol) {
      result.converged = true;
      break;
    }
  }
  result.V = V;
  result.Q = QFromV(mdp, V);  // Q = r + γ P V
  result.pi = GreedyPolicy(result.Q);
  result.residual = (result.Q.rowwise().maxCoeff() - V).lpNorm<Eigen::Infinity>();  // ‖T*V − V‖∞
  // ‖V − V*‖∞ ≤ ‖T*V − V‖∞ / (1 − γ), the a-posteriori bound; keep the sharper of the two.
  result.error_bound = std::min(step_bound, result.residual / (1.0 - gamma));
  return result;
}

OptimalControlResult PolicyIteration(const TabularMdp& mdp, const DpOptions& options) {
  mdp.Validate();
  options.Validate();
  OptimalControlResult result;
  Eigen::VectorXi actions = Eigen::VectorXi::Zero(mdp.S);  // π_0(s) = 0
  MatrixXd Q;
  for (int k = 0; k < options.max_iterations; ++k) {
    const MatrixXd pi = DeterministicPolicy(mdp, actions);
    Q = EvaluatePolicyQ(mdp, pi);  // Q^{π_k}, exact
    result.iterations = k + 1;
    // Greedy improvement with a tie margin: switch only on a strict improvement.
    const double margin = 1e-12 * (1.0 + Q.lpNorm<Eigen::Infinity>());
    bool changed = false;
    for (Index s = 0; s < mdp.S; ++s) {
      Index best = actions(s);
      for (Index a = 0; a < mdp.A; ++a)
        if (Q(s, a) > Q(s, best) + margin) best = a;  // π_{k+1}(s) ∈ argmax_a Q^{π_k}(s, a)
      if (best != actions(s)) {
        actions(s) = static_cast<int>(best);
        changed = true;
      }
    }
    if (!changed) {
      result.converged = true;
      break;
    }
  }
  result.pi = DeterministicPolicy(mdp, actions);
  result.V = EvaluatePolicy(mdp, result.pi);  // V* = V^{π*}
  result.Q = QFromV(mdp, result.V);           // Q* = r + γ P V*
  result.residual =
      (result.Q.rowwise().maxCoeff() - result.V).lpNorm<Eigen::Infinity>();  // ‖T*V − V‖∞
  result.error_bound = result.residual / (1.0 - mdp.gamma);  // ‖V − V*‖∞ ≤ ‖T*V − V‖∞/(1 − γ)
  return result;
}

VectorXd SoftMaximum(const MatrixXd& Q, double temperature) {
  RequireTemperature(temperature);
  RequireNonEmpty(Q.cols(), "Q");
  RequireFinite(Q, "Q");
  const VectorXd m = Q.rowwise().maxCoeff();  // m(s) = max_a Q(s, a), for stability
  // V_τ(s) = m(s) + τ log Σ_a exp((Q(s, a) − m(s))/τ); every exponent is ≤ 0 and one is 0.
  const VectorXd sums = ((Q.colwise() - m) / temperature).array().exp().matrix().rowwise().sum();
  return m + temperature * sums.array().log().matrix();
}

MatrixXd SoftmaxPolicy(const MatrixXd& Q, double temperature) {
  RequireTemperature(temperature);
  RequireNonEmpty(Q.cols(), "Q");
  RequireFinite(Q, "Q");
  const VectorXd m = Q.rowwise().maxCoeff();
  MatrixXd pi = ((Q.colwise() - m) / temperature).array().exp().matrix();  // exp((Q − m)/τ)
  const VectorXd z = pi.rowwise().sum();                                   // partition function
  for (Index s = 0; s < pi.rows(); ++s) pi.row(s) /= z(s);  // π(a|s) = exp(Q/τ)/Σ_b exp(Q/τ)
  return pi;
}

VectorXd PolicyEntropy(const MatrixXd& pi) {
  RequireAllNonNegative(pi, "pi");
  VectorXd H = VectorXd::Zero(pi.rows());
  for (Index s = 0; s < pi.rows(); ++s)
    for (Index a = 0; a < pi.cols(); ++a)
      if (pi(s, a) > 0.0) H(s) -= pi(s, a) * std::log(pi(s, a));  // H = −Σ π log π, 0 log 0 = 0
  return H;
}

MatrixXd SoftBellmanOptimalityQ(const TabularMdp& mdp, const MatrixXd& Q, double temperature) {
  mdp.Validate();
  RequireShape(Q, mdp.S, mdp.A, "Q");
  const VectorXd V_soft = SoftMaximum(Q, temperature);  // V_τ(s') = τ log Σ exp(Q(s', ·)/τ)
  return mdp.r + mdp.gamma * ExpectNext(mdp, V_soft);   // T*_τ Q = r + γ P V_τ
}

MatrixXd SoftBellmanExpectationQ(const TabularMdp& mdp,
                                 const MatrixXd& pi,
                                 const MatrixXd& Q,
                                 double temperature) {
  mdp.Validate();
  ValidatePolicy(mdp, pi);
  RequireTemperature(temperature);
  RequireShape(Q, mdp.S, mdp.A, "Q");
  RequireFinite(Q, "Q");
  // V(s') = Σ_{a'} π(a'|s') Q(s', a') + τ H(π)(s') = Σ π (Q − τ log π).
  const VectorXd V_next = PolicyAverage(pi, Q) + temperature * PolicyEntropy(pi);
  return mdp.r + mdp.gamma * ExpectNext(mdp, V_next);  // T^π_τ Q = r + γ P V
}

MatrixXd EvaluateSoftPolicyQ(const TabularMdp& mdp, const MatrixXd& pi, double temperature) {
  RequireTemperature(temperature);
  const MatrixXd P_pi = PolicyTransition(mdp, pi);
  const VectorXd r_soft = PolicyReward(mdp, pi) + temperature * PolicyEntropy(pi);  // r_π + τ H(π)
  const MatrixXd system = MatrixXd::Identity(mdp.S, mdp.S) - mdp.gamma * P_pi;      // I − γ P_π
  const VectorXd V = system.partialPivLu().solve(r_soft);  // V^π_τ = (I − γP_π)^{-1}(r_π + τH)
  MNEMO_CHECK(V.allFinite()) << "soft policy evaluation produced a non-finite value";
  return mdp.r + mdp.gamma * ExpectNext(mdp, V);  // Q^π_τ = r + γ P V^π_τ
}

VectorXd EvaluateSoftPolicy(const TabularMdp& mdp, const MatrixXd& pi, double temperature) {
  RequireTemperature(temperature);
  const MatrixXd P_pi = PolicyTransition(mdp, pi);
  const VectorXd r_soft = PolicyReward(mdp, pi) + temperature * PolicyEntropy(pi);  // r_π + τ H(π)
  const MatrixXd system = MatrixXd::Identity(mdp.S, mdp.S) - mdp.gamma * P_pi;      // I − γ P_π
  const VectorXd V = system.partialPivLu().solve(r_soft);  // V^π_τ = (I − γP_π)^{-1}(r_π + τH)
  MNEMO_CHECK(V.allFinite()) << "soft policy evaluation produced a non-finite value";
  return V;
}

MatrixXd SoftPolicyImprovement(const TabularMdp& mdp, const MatrixXd& pi, double temperature) {
  return SoftmaxPolicy(EvaluateSoftPolicyQ(mdp, pi, temperature), temperature);  // softmax(Q^π_τ/τ)
}

MatrixXd GreedyPolicyImprovement(const TabularMdp& mdp, const MatrixXd& pi) {
  return GreedyPolicy(EvaluatePolicyQ(mdp, pi));  // greedy(Q^π)
}

namespace {
// Fills V, pi, residual, error_bound and converged of a soft result from its Q.
void FinishSoft(const TabularMdp& mdp, double temperature, double tol, SoftControlResult& result) {
  result.V = SoftMaximum(result.Q, temperature);     // V*_τ = V_τ(Q)
  result.pi = SoftmaxPolicy(result.Q, temperature);  // π*_τ = softmax(Q/τ)
  result.residual = (SoftBellmanOptimalityQ(mdp, result.Q, temperature) - result.Q)
                        .lpNorm<Eigen::Infinity>();          // ‖T*_τ Q − Q‖∞
  result.error_bound = result.residual / (1.0 - mdp.gamma);  // ≥ ‖Q − Q*_τ‖∞ (γ-contraction)
  result.converged = result.error_bound <= tol;
}
}  // namespace

SoftControlResult SoftPolicyIteration(const TabularMdp& mdp,
                                      double temperature,
                                      const DpOptions& options) {
  mdp.Validate();
  options.Validate();
  RequireTemperature(temperature);
  SoftControlResult result;
  MatrixXd pi = UniformPolicy(mdp);  // π_0 uniform
  for (int k = 0; k < options.max_iterations; ++k) {
    result.Q = EvaluateSoftPolicyQ(mdp, pi, temperature);  // Q_k = Q^{π_k}_τ
    result.iterations = k + 1;
    const double residual = (SoftBellmanOptimalityQ(mdp, result.Q, temperature) - result.Q)
                                .lpNorm<Eigen::Infinity>();  // ‖T*_τ Q_k − Q_k‖∞
    if (residual / (1.0 - mdp.gamma) <= options.tol) break;
    pi = SoftmaxPolicy(result.Q, temperature);  // π_{k+1} = softmax(Q_k/τ)
  }
  FinishSoft(mdp, temperature, options.tol, result);
  return result;
}

SoftControlResult SoftValueIteration(const TabularMdp& mdp,
                                     double temperature,
                                     const DpOptions& options) {
  mdp.Validate();
  options.Validate();
  RequireTemperature(temperature);
  SoftControlResult result;
  result.Q = MatrixXd::Zero(mdp.S, mdp.A);  // Q_0 = 0
  for (int k = 0; k < options.max_iterations; ++k) {
    const MatrixXd Q_next = SoftBellmanOptimalityQ(mdp, result.Q, temperature);  // T*_τ Q_k
    const double step = (Q_next - result.Q).lpNorm<Eigen::Infinity>();
    result.Q = Q_next;
    result.iterations = k + 1;
    if (mdp.gamma / (1.0 - mdp.gamma) * step <= options.tol) break;  // ‖Q_{k+1} − Q*_τ‖∞ bound
  }
  FinishSoft(mdp, temperature, options.tol, result);
  return result;
}

MatrixXd KlProximalStep(const TabularMdp& mdp, const MatrixXd& pi, double eta) {
  RequirePositive(eta, "eta");
  const MatrixXd Q = EvaluatePolicyQ(mdp, pi);  // Q^π (validates mdp and pi)
  MatrixXd next = MatrixXd::Zero(mdp.S, mdp.A);
  for (Index s = 0; s < mdp.S; ++s) {
    // Log-weights ℓ(a) = log π(a|s) + Q^π(s, a)/η on the support of π(·|s).
    double max_log = -std::numeric_limits<double>::infinity();
    for (Index a = 0; a < mdp.A; ++a)
      if (pi(s, a) > 0.0) max_log = std::max(max_log, std::log(pi(s, a)) + Q(s, a) / eta);
    double z = 0.0;
    for (Index a = 0; a < mdp.A; ++a)
      if (pi(s, a) > 0.0) {
        next(s, a) = std::exp(std::log(pi(s, a)) + Q(s, a) / eta - max_log);  // ∝ π exp(Q/η)
        z += next(s, a);
      }
    MNEMO_CHECK(z >= 1.0) << "the maximal log-weight contributes exp(0) = 1";
    next.row(s) /= z;  // normalise: (T_η π)(·|s) sums to 1
  }
  return next;
}

}  // namespace mnemo::theory
