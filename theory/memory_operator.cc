#include "theory/memory_operator.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

void RequireSameShapeForMemory(const GaussianPolicyTable& a,
                               const GaussianPolicyTable& b,
                               const char* field) {
  if (a.mean.rows() != b.mean.rows() || a.mean.cols() != b.mean.cols())
    ThrowInvalid(field, fmt::format("has shape {} x {}, expected {} x {}", b.mean.rows(),
                                    b.mean.cols(), a.mean.rows(), a.mean.cols()));
}

}  // namespace

GaussianPolicyTable MemoryOperator(const GaussianPolicyTable& anchor,
                                   const GaussianPolicyTable& memory,
                                   double lambda_prox,
                                   ProxKL direction) {
  anchor.Validate();
  memory.Validate();
  RequireSameShapeForMemory(anchor, memory, "memory");
  RequirePositive(lambda_prox, "lambda_prox");
  GaussianPolicyTable out{Eigen::MatrixXd(anchor.mean.rows(), anchor.mean.cols()),
                          Eigen::MatrixXd(anchor.mean.rows(), anchor.mean.cols())};
  for (Eigen::Index s = 0; s < anchor.num_states(); ++s) {
    // M_π[π](·|s) = argmin W₂²(·, ν(·|s)) + λ KL(·) with the anchor π(·|s).
    const DiagGaussian m =
        GaussianProx(memory.At(s), anchor.At(s), lambda_prox, direction).minimiser;
    out.mean.row(s) = m.mean.transpose();
    out.std.row(s) = m.std.transpose();
  }
  return out;
}

GaussianPolicyTable InterpolatePolicies(const GaussianPolicyTable& a,
                                        const GaussianPolicyTable& b,
                                        double eta) {
  a.Validate();
  b.Validate();
  RequireSameShapeForMemory(a, b, "b");
  RequireInRange(eta, 0.0, 1.0, "eta");
  // (1 − η)(μ_a, σ_a) + η(μ_b, σ_b): the W₂ geodesic between commuting Gaussians.
  return GaussianPolicyTable{(1.0 - eta) * a.mean + eta * b.mean,
                             (1.0 - eta) * a.std + eta * b.std};
}

GaussianPolicyTable JointOperator::Apply(const GaussianPolicyTable& pi, double eta) const {
  const GaussianPolicyTable t_pi = policy_operator.Apply(pi);                           // Tπ
  const GaussianPolicyTable m_pi = MemoryOperator(pi, memory, lambda_prox, direction);  // M_π[π]
  return InterpolatePolicies(t_pi, m_pi, eta);  // Φ_η π = (1 − η)Tπ + η M_π[π]
}

Eigen::Matrix2d ProxAnchorJacobian(
    double m_h, double s_h, double m_a, double s_a, double lambda_prox, ProxKL direction) {
  const double rho = lambda_prox;
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, m_h), Eigen::VectorXd::Constant(1, s_h)};
  const DiagGaussian anchor{Eigen::VectorXd::Constant(1, m_a), Eigen::VectorXd::Constant(1, s_a)};
  const DiagGaussian prox = GaussianProx(hist, anchor, rho, direction).minimiser;
  const double m = prox.mean(0), s = prox.std(0);
  Eigen::Matrix2d jac;
  if (direction == ProxKL::kForward) {
    const double k = 2.0 * s_a * s_a + rho;                 // 2s_a² + λ
    const double x = s / s_a;                               // x = s*/s_a
    jac(0, 0) = rho / k;                                    // a = ∂m*/∂m_a
    jac(0, 1) = 4.0 * rho * s_a * (m_h - m_a) / (k * k);    // b = ∂m*/∂s_a
    jac(1, 0) = 0.0;                                        // s* does not depend on m_a
    jac(1, 1) = 2.0 * rho * x * x * x / (k * x * x + rho);  // e = ∂s*/∂s_a
    return jac;
  }
  // Reverse: f = (m − m_h)² + (s − s_h)² + λ[log(s/s_a) + (s_a² + (m_a − m)²)/(2s²) − ½].
  const double s2 = s * s, s3 = s2 * s, s4 = s2 * s2;
  const double dm = m - m_a;
  Eigen::Matrix2d hess;  // H = ∂²f/∂(m, s)²
  hess(0, 0) = 2.0 + rho / s2;
  hess(0, 1) = hess(1, 0) = -2.0 * rho * dm / s3;
  hess(1, 1) = 2.0 - rho / s2 + 3.0 * rho * (s_a * s_a + dm * dm) / s4;
  Eigen::Matrix2d mixed;  // C = ∂²f/∂(m, s)∂(m_a, s_a)
  mixed(0, 0) = -rho / s2;
  mixed(0, 1) = 0.0;
  mixed(1, 0) = 2.0 * rho * dm / s3;  // −2λ(m_a − m)/s³
  mixed(1, 1) = -2.0 * rho * s_a / s3;
  return -hess.inverse() * mixed;  // J = −H⁻¹C (implicit function theorem)
}

JointIterationTrace IterateJointOperator(const JointOperator& phi,
                                         const GaussianPolicyTable& pi0,
                                         const std::function<double(int)>& eta_schedule,
                                         int steps) {
  if (steps < 0) ThrowInvalid("steps", fmt::format("must be >= 0 (got {})", steps));
  const GaussianPolicyTable& target = phi.policy_operator.target();  // π*
  JointIterationTrace trace;
  trace.error.reserve(steps + 1);
  trace.memory_distance.reserve(steps);
  trace.eta.reserve(steps);
  GaussianPolicyTable pi = pi0;
  trace.error.push_back(StateAveragedW2(pi, target));  // e_0
  for (int t = 0; t < steps; ++t) {
    const double eta = eta_schedule(t);  // η_t
    const GaussianPolicyTable t_pi = phi.policy_operator.Apply(pi);
    const GaussianPolicyTable m_pi = MemoryOperator(pi, phi.memory, phi.lambda_prox, phi.direction);
    trace.memory_distance.push_back(StateAveragedW2(m_pi, target));  // W̄₂(M_π[π_t], π*)
    trace.eta.push_back(eta);
    pi = InterpolatePolicies(t_pi, m_pi, eta);           // π_{t+1} = Φ_{η_t} π_t
    trace.error.push_back(StateAveragedW2(pi, target));  // e_{t+1}
  }
  trace.last = pi;
  return trace;
}

}  // namespace mnemo::theory
