// Claim E (App. E, eq. 51–55): properties of the corrected characterisation of when a linear
// momentum scheme g̃_t = Σ_i α_{t,i} g_i with data-independent α reproduces the Mnemo-G direction
// g̃_t = J_π(s_t)[(1 − λ) h_t + λ Σ_i w_i(s_t) h_i] for all sequences:
//   λ ∈ (0, 1], J_π state-dependent or w depending on the data  ⇒ no α (certified residual > 0);
//   J_π constant, w data-independent, λ constant                ⇒ α = λ w + (1 − λ) e_t;
//   λ = 0                                                        ⇒ α = e_t (the boundary witness).
// Instances near the boundary: ε (state-dependence of J_π) down to 0.03, τ up to 30 (nearly
// uniform weights), λ down to 0.01. Eight sequences per system, t ∈ [2, 6].
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "properties/generators.h"
#include "reference/retrieval.h"
#include "theory/momentum_system.h"

namespace mnemo::theory {
namespace {

const bool kEMomentumRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=5151", /*overwrite=*/0) == 0;
}();

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using properties::DoubleInRange;
using properties::DoubleVector;
using properties::IntInRange;

constexpr Index kDs = 3, kDa = 2, kDh = 3;
constexpr int kSequences = 8;

MatrixXd EMomentumFromVector(const std::vector<double>& x, Index rows, Index cols) {
  MatrixXd m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = x[static_cast<std::size_t>(i + rows * j)];
  return m;
}

enum class Weights { kAttention, kUniform, kKeyOnly };

struct System {
  MatrixXd G;                // stacked eq. 52, column i = J_π(s_i) h_i
  VectorXd b;                // stacked g̃_t
  VectorXd alpha_candidate;  // λ w + (1 − λ) e_t from the first sequence
  int t = 0;
};

// Draws an instance (logged at full precision) and stacks eq. 52 over kSequences sequences.
System EMomentumDraw(bool state_dependent_jacobian, Weights weights, bool lambda_zero) {
  TanhPolicy policy;
  policy.U = EMomentumFromVector(*DoubleVector(kDh * kDs, -2.0, 2.0), kDh, kDs);
  policy.action_dim = kDa;
  policy.epsilon = state_dependent_jacobian ? std::pow(10.0, *DoubleInRange(-1.5, 0.0)) : 0.0;
  RetrievalOptions ret;
  ret.similarity.kernel = SimilarityKernel::kAttention;
  ret.similarity.w_key = EMomentumFromVector(*DoubleVector(2 * kDs, -1.5, 1.5), 2, kDs);
  ret.similarity.w_query = MatrixXd::Zero(2, kDs);
  const MatrixXd wq = EMomentumFromVector(*DoubleVector(2 * kDs, -1.5, 1.5), 2, kDs);
  if (weights == Weights::kAttention) ret.similarity.w_query = wq;
  if (weights == Weights::kKeyOnly) ret.similarity.w_query.col(kDs - 1) = wq.col(kDs - 1);
  ret.temperature = std::pow(10.0, *DoubleInRange(-0.5, 1.5));
  const double lambda = lambda_zero ? 0.0 : std::pow(10.0, *DoubleInRange(-2.0, 0.0));
  const int t = *IntInRange(2, 6);
  RC_LOG() << std::setprecision(17) << "U=\n"
           << policy.U << "\nepsilon=" << policy.epsilon << "\nW_q=\n"
           << ret.similarity.w_query << "\nW_k=\n"
           << ret.similarity.w_key << "\ntau=" << ret.temperature << " lambda=" << lambda
           << " t=" << t << "\n";
  const Index dt = policy.ParamDim();
  System sys;
  sys.t = t;
  sys.G = MatrixXd::Zero(dt * kSequences, t);
  sys.b = VectorXd::Zero(dt * kSequences);
  for (int n = 0; n < kSequences; ++n) {
    MatrixXd S = EMomentumFromVector(*DoubleVector(t * kDs, -2.0, 2.0), t, kDs);
    S.col(kDs - 1).setOnes();  // constant coordinate: a key-only query reads just this
    const MatrixXd H = EMomentumFromVector(*DoubleVector(t * kDa, -2.0, 2.0), t, kDa);
    RC_LOG() << std::setprecision(17) << "sequence " << n << " states=\n"
             << S << "\nh=\n"
             << H << "\n";
    const VectorXd s_t = S.row(t - 1).transpose();
    const MatrixXd J_t = policy.Jacobian(s_t);
    for (int i = 0; i < t; ++i)
      sys.G.block(n * dt, i, dt, 1) = policy.Jacobian(S.row(i).transpose()) * H.row(i).transpose();
    const RetrievalResult r = Retrieve(s_t, S, H, ret);  // h^hist = Σ w_i(s_t) h_i
    sys.b.segment(n * dt, dt) =
        J_t * ((1.0 - lambda) * H.row(t - 1).transpose() + lambda * r.aggregate);
    if (n == 0) {
      sys.alpha_candidate = VectorXd::Zero(t);
      for (std::size_t j = 0; j < r.indices.size(); ++j)
        sys.alpha_candidate(r.indices[j]) = lambda * r.weights(j);
      sys.alpha_candidate(t - 1) += 1.0 - lambda;
    }
  }
  return sys;
}

double RelativeResidual(const System& s, const VectorXd& alpha) {
  return (s.G * alpha - s.b).norm() / s.b.norm();
}

// (55) fails (J_π depends on s), λ > 0: no data-independent α, certified.
RC_GTEST_PROP(EMomentum, NoLinearSchemeWhenJacobianDependsOnState, ()) {
  const Weights w = *rc::gen::element(Weights::kAttention, Weights::kUniform, Weights::kKeyOnly);
  const System s = EMomentumDraw(/*state_dependent_jacobian=*/true, w, /*lambda_zero=*/false);
  const LeastSquaresCertificate c = MinimalResidual(s.G, s.b);
  RC_LOG() << std::setprecision(17) << "residual=" << c.relative_residual
           << " certified=" << c.certified_lower << "\n";
  RC_ASSERT(c.certified_lower > 1e-9);
}

// J_π constant but w depends on the query s_t, λ > 0: no data-independent α, certified.
RC_GTEST_PROP(EMomentum, NoLinearSchemeWhenWeightsDependOnQuery, ()) {
  const System s = EMomentumDraw(/*state_dependent_jacobian=*/false, Weights::kAttention, false);
  const LeastSquaresCertificate c = MinimalResidual(s.G, s.b);
  RC_LOG() << std::setprecision(17) << "certified=" << c.certified_lower << "\n";
  RC_ASSERT(c.certified_lower > 1e-9);
}

// J_π constant, w independent of s_t but dependent on the keys s_i: still no α — the paper's
// exceptional condition is necessary, not sufficient.
RC_GTEST_PROP(EMomentum, NoLinearSchemeWhenWeightsDependOnKeysOnly, ()) {
  const System s = EMomentumDraw(/*state_dependent_jacobian=*/false, Weights::kKeyOnly, false);
  const LeastSquaresCertificate c = MinimalResidual(s.G, s.b);
  RC_LOG() << std::setprecision(17) << "certified=" << c.certified_lower << "\n";
  RC_ASSERT(c.certified_lower > 1e-9);
}

// J_π constant, data-independent (uniform) w, constant λ: α = λ w + (1 − λ) e_t reproduces g̃_t
// on every sequence at once.
RC_GTEST_PROP(EMomentum, ExceptionalCaseIsReproducedByExplicitAlpha, ()) {
  const System s = EMomentumDraw(/*state_dependent_jacobian=*/false, Weights::kUniform, false);
  const double res = RelativeResidual(s, s.alpha_candidate);
  RC_LOG() << std::setprecision(17) << "alpha=" << s.alpha_candidate.transpose()
           << " residual=" << res << "\n";
  RC_ASSERT(res <= 1e-13);
  RC_ASSERT(std::abs(s.alpha_candidate.sum() - 1.0) <= 1e-14);  // Σ α = (1 − λ) + λ Σ w = 1
}

// λ = 0 (allowed by eq. 45): α = e_t reproduces g̃_t whatever J_π and w — the boundary case where
// the necessity claim as written fails.
RC_GTEST_PROP(EMomentum, LambdaZeroIsReproducedByTheLastGradient, ()) {
  const System s = EMomentumDraw(/*state_dependent_jacobian=*/true, Weights::kAttention, true);
  VectorXd e_t = VectorXd::Zero(s.t);
  e_t(s.t - 1) = 1.0;
  RC_ASSERT(RelativeResidual(s, e_t) <= 1e-15);
}

}  // namespace
}  // namespace mnemo::theory
