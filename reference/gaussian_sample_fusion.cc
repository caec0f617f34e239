#include "reference/gaussian_sample_fusion.h"

#include <fmt/format.h>

#include <cmath>

#include "core/errors.h"

namespace mnemo {

void GaussianSampleFusionOptions::Validate() const {
  sinkhorn.Validate();
  if (transport != SampleTransport::kAsWritten &&
      transport != SampleTransport::kBarycentricProjection)
    ThrowInvalid("transport",
                 fmt::format("unknown SampleTransport (got {})", static_cast<int>(transport)));
  if (ddof != 0 && ddof != 1) ThrowInvalid("ddof", fmt::format("must be 0 or 1 (got {})", ddof));
  RequireNonNegative(std_floor, "std_floor");
}

GaussianSampleFusionResult GaussianSampleFuse(const Eigen::MatrixXd& source,
                                              const Eigen::MatrixXd& target,
                                              const GaussianSampleFusionOptions& options) {
  options.Validate();
  if (source.rows() < 2)
    ThrowInvalid("source", fmt::format("needs at least 2 samples (rows) (got {})", source.rows()));
  if (source.cols() < 1) ThrowInvalid("source", "needs at least 1 column (got 0)");
  if (target.rows() != source.rows() || target.cols() != source.cols())
    ThrowInvalid("target", fmt::format("has shape {}x{}, expected {}x{} (the shape of source)",
                                       target.rows(), target.cols(), source.rows(), source.cols()));
  RequireFinite(source, "source");
  RequireFinite(target, "target");

  const Eigen::Index n = source.rows();
  const Eigen::Index d = source.cols();
  const double nd = static_cast<double>(n);
  const Eigen::VectorXd uniform = Eigen::VectorXd::Constant(n, 1.0 / nd);  // marginals 1/n
  Eigen::MatrixXd cost(n, n);
  for (Eigen::Index q = 0; q < n; ++q)
    for (Eigen::Index p = 0; p < n; ++p)
      cost(p, q) = (source.row(p) - target.row(q)).squaredNorm();  // C_pq = ‖a_p − b_q‖² (l. 19)
  if (!cost.allFinite())
    ThrowInvalid("target", fmt::format("squared distances ‖a_p − b_q‖² to source overflow (max "
                                       "|entry| of source {}, of target {})",
                                       FormatNumber(source.cwiseAbs().maxCoeff()),
                                       FormatNumber(target.cwiseAbs().maxCoeff())));

  GaussianSampleFusionResult result;
  result.sinkhorn = Sinkhorn(uniform, uniform, cost, options.sinkhorn);  // P* (line 24)
  const Eigen::MatrixXd& plan = result.sinkhorn.plan;
  if (options.transport == SampleTransport::kAsWritten) {
    result.transported = plan.transpose() * source;  // Ã = P*ᵀ A (line 27)
  } else {
    result.transported = nd * (plan.transpose() * source);  // Ã = n P*ᵀ A (barycentric map)
  }
  const Eigen::MatrixXd& moved = result.transported;
  result.fused.mean = moved.colwise().mean().transpose();  // μ̃ = mean(Ã) over rows (line 28)
  result.fused.std.resize(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    // σ̃_j = sqrt(Σ_q (Ã_qj − μ̃_j)² / (n − ddof)) (line 28)
    const double ss = (moved.col(j).array() - result.fused.mean(j)).square().sum();
    result.fused.std(j) = std::sqrt(ss / (nd - options.ddof));
    if (result.fused.std(j) < options.std_floor) {  // the caller's explicit floor (options)
      result.fused.std(j) = options.std_floor;
      ++result.floored;
    }
  }
  // The outcome: a valid Gaussian? a converged plan?
  result.converged = result.sinkhorn.converged;
  result.valid = result.fused.mean.allFinite() && result.fused.std.allFinite() &&
                 (result.fused.std.array() > 0.0).all();
  if (!result.valid) {
    Eigen::Index j = 0;
    for (; j < d; ++j)
      if (!(std::isfinite(result.fused.mean(j)) && std::isfinite(result.fused.std(j)) &&
            result.fused.std(j) > 0.0))
        break;
    result.message = fmt::format(
        "fused is not a valid Gaussian: coordinate {} has mean {}, std {} (std(Ã) vanishes for a "
        "constant source coordinate, for large epsilon, or for a zero plan; set std_floor > 0 to "
        "floor it)",
        j, FormatNumber(result.fused.mean(j)), FormatNumber(result.fused.std(j)));
  }
  if (!result.converged)
    result.message += fmt::format("{}Sinkhorn did not converge: {}",
                                  result.message.empty() ? "" : "; ", result.sinkhorn.message);
  return result;
}

GaussianSampleFusionResult GaussianSampleFuse(const DiagGaussian& current,
                                              const DiagGaussian& hist,
                                              Eigen::Index n,
                                              Rng& rng,
                                              const GaussianSampleFusionOptions& options) {
  RequireSameDim(current, hist, "current", "hist");
  options.Validate();
  if (n < 2) ThrowInvalid("n", fmt::format("must be >= 2 (got {})", n));
  // {a_p} ~ π_t first, then {b_q} ~ π_hist, one row per sample (line 19).
  const Eigen::MatrixXd source = SampleDiagGaussian(current.mean, current.std, n, rng);  // A
  const Eigen::MatrixXd target = SampleDiagGaussian(hist.mean, hist.std, n, rng);        // B
  return GaussianSampleFuse(source, target, options);
}

}  // namespace mnemo
