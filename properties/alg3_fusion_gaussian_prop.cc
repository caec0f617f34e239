// alg3-fusion, Gaussian readings. The laws the witnesses rest on, on random samples and ε:
//   - as written (line 27, Ã = P*ᵀA with 1/n marginals): mean(Ã) = mean(A)/n;
//   - barycentric map (Ã = n P*ᵀA): mean(Ã) = mean(A), the source's sample mean;
//   - neither depends on ρ, whereas eq. 15's π^align(ρ) has its mean strictly between m_h and
//     m_a and its std between σ_h and σ_t for every ρ > 0, moving monotonically from π^hist
//     (ρ → 0) to π_t (ρ → ∞) — so a ρ-free fusion is π^align for at most one ρ per instance,
//     and the as-written mean (outside [m_h, m_a]) for none.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>

#include "core/rng.h"
#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"

namespace mnemo::properties {
namespace {

const bool kAlg3FusionGaussianRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=3277", /*overwrite=*/0) == 0;
}();

struct SampleCase {
  Eigen::MatrixXd source, target;
  GaussianSampleFusionOptions options;
};

SampleCase DrawSamples() {
  SampleCase sc;
  const int n = *IntInRange(2, 24), d = *IntInRange(1, 3);
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  const double shift = *DoubleInRange(-10, 10), scale = std::pow(10.0, *DoubleInRange(-1, 1));
  sc.source =
      shift +
      scale *
          SampleDiagGaussian(Eigen::VectorXd::Zero(d), Eigen::VectorXd::Ones(d), n, rng).array();
  sc.target = SampleDiagGaussian(
      Eigen::VectorXd::Constant(d, *DoubleInRange(-10, 10)),
      Eigen::VectorXd::Constant(d, std::pow(10.0, *DoubleInRange(-1, 1))), n, rng);
  // ε from 1% to 100% of the mean cost: from a nearly unregularised plan (≈ a permutation) to a
  // smooth one (≈ 1/n²). Below that Sinkhorn needs too many sweeps for a property test.
  double mean_cost = 0.0;
  for (int p = 0; p < n; ++p)
    for (int q = 0; q < n; ++q) mean_cost += (sc.source.row(p) - sc.target.row(q)).squaredNorm();
  mean_cost /= double(n) * n;
  sc.options.sinkhorn.epsilon = mean_cost * std::pow(10.0, *DoubleInRange(-2, 0));
  sc.options.sinkhorn.tol = 1e-11;
  sc.options.sinkhorn.max_iter = 20000;
  RC_LOG() << std::setprecision(17) << "n=" << n << " d=" << d
           << " eps=" << sc.options.sinkhorn.epsilon << "\n";
  return sc;
}

RC_GTEST_PROP(Alg3FusionGaussian, AsWrittenFusedMeanIsTheSourceMeanOverN, ()) {
  SampleCase sc = DrawSamples();
  sc.options.transport = SampleTransport::kAsWritten;
  const GaussianSampleFusionResult r = GaussianSampleFuse(sc.source, sc.target, sc.options);
  RC_PRE(r.sinkhorn.converged);
  const double n = static_cast<double>(sc.source.rows());
  const Eigen::VectorXd expected = sc.source.colwise().mean().transpose() / n;
  // mean(P*ᵀA) = (P*1)ᵀA/n; the row marginal P*1 is 1/n up to the marginal error.
  const double tol = (r.sinkhorn.marginal_error + 1e-13) * sc.source.cwiseAbs().maxCoeff();
  RC_ASSERT((r.fused.mean - expected).lpNorm<Eigen::Infinity>() <= tol);
}

RC_GTEST_PROP(Alg3FusionGaussian, BarycentricFusedMeanIsTheSourceMean, ()) {
  SampleCase sc = DrawSamples();
  sc.options.transport = SampleTransport::kBarycentricProjection;
  const GaussianSampleFusionResult r = GaussianSampleFuse(sc.source, sc.target, sc.options);
  RC_PRE(r.sinkhorn.converged);
  const double n = static_cast<double>(sc.source.rows());
  const Eigen::VectorXd expected = sc.source.colwise().mean().transpose();
  const double tol = n * (r.sinkhorn.marginal_error + 1e-13) * sc.source.cwiseAbs().maxCoeff();
  RC_ASSERT((r.fused.mean - expected).lpNorm<Eigen::Infinity>() <= tol);
}

RC_GTEST_PROP(Alg3FusionGaussian, AlignmentLiesBetweenHistoryAndCurrentForEveryRho, ()) {
  const double m_h = *DoubleInRange(-10, 10), m_a = *DoubleInRange(-10, 10);
  const double s_h = std::pow(10.0, *DoubleInRange(-3, 3)),
               s_a = std::pow(10.0, *DoubleInRange(-3, 3));
  const double rho = std::pow(10.0, *DoubleInRange(-6, 6));
  const double rho2 = rho * std::pow(10.0, *DoubleInRange(0, 3));  // ρ' ≥ ρ
  RC_LOG() << std::setprecision(17) << "m_h=" << m_h << " s_h=" << s_h << " m_a=" << m_a
           << " s_a=" << s_a << " rho=" << rho << " rho'=" << rho2 << "\n";
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, m_h), Eigen::VectorXd::Constant(1, s_h)};
  const DiagGaussian cur{Eigen::VectorXd::Constant(1, m_a), Eigen::VectorXd::Constant(1, s_a)};
  const DiagGaussian p1 = GaussianProx(hist, cur, rho, ProxKL::kForward).minimiser;
  const DiagGaussian p2 = GaussianProx(hist, cur, rho2, ProxKL::kForward).minimiser;
  const double tol_m = 1e-15 * (std::abs(m_h) + std::abs(m_a)), tol_s = 1e-15 * (s_h + s_a);
  RC_ASSERT(p1.mean(0) >= std::min(m_h, m_a) - tol_m && p1.mean(0) <= std::max(m_h, m_a) + tol_m);
  RC_ASSERT(p1.std(0) >= std::min(s_h, s_a) - tol_s && p1.std(0) <= std::max(s_h, s_a) + tol_s);
  // Monotone in ρ: a larger ρ is no farther from π_t in the mean and in the std.
  RC_ASSERT(std::abs(p2.mean(0) - m_a) <= std::abs(p1.mean(0) - m_a) + tol_m);
  RC_ASSERT(std::abs(p2.std(0) - s_a) <= std::abs(p1.std(0) - s_a) + tol_s);
}

}  // namespace
}  // namespace mnemo::properties
