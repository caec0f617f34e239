#include "reference/state_similarity.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace mnemo {
namespace {

constexpr const char* kKernelNames = "mixed, cosine, euclidean, inverse_distance, attention";

// cos(s, s_i) = ⟨s, s_i⟩ / (‖s‖ ‖s_i‖ + ε); 0 when either vector is zero (eq. 19).
double Cosine(const Eigen::VectorXd& s, const Eigen::VectorXd& s_i, double eps) {
  const double inner = s.dot(s_i);             // ⟨s, s_i⟩
  const double norms = s.norm() * s_i.norm();  // ‖s‖ ‖s_i‖
  return inner / (norms + eps);                // cos, eq. 19
}

// κ(s, s_i) for dimension-checked, finite inputs and validated options.
double Kernel(const Eigen::VectorXd& s,
              const Eigen::VectorXd& s_i,
              const SimilarityOptions& options) {
  const double eps = options.eps;
  switch (options.kernel) {
    case SimilarityKernel::kEuclidean:
      return -(s - s_i).squaredNorm();  // κ_Euc = −‖s − s_i‖², eq. 59
    case SimilarityKernel::kInverseDistance:
      return 1.0 / ((s - s_i).norm() + eps);  // κ = 1 / (‖s − s_i‖ + ε), eq. 60
    case SimilarityKernel::kCosine:
      return Cosine(s, s_i, eps);  // κ = cos(s, s_i), eq. 19
    case SimilarityKernel::kMixed: {
      const double alpha = options.alpha;
      const double cos = Cosine(s, s_i, eps);               // cos(s, s_i), eq. 19
      const double dist = (s - s_i).norm();                 // ‖s − s_i‖₂
      const double scale = std::max(s.norm(), s_i.norm());  // max(‖s‖₂, ‖s_i‖₂)
      const double proximity = 1.0 - dist / (scale + eps);  // 1 − ‖s − s_i‖ / (max + ε), eq. 19
      return alpha * cos + (1.0 - alpha) * proximity;  // sim = α cos + (1 − α) prox, eq. 19
    }
    case SimilarityKernel::kAttention: {
      const Eigen::Index d = options.w_query.rows();
      const Eigen::VectorXd q = options.w_query * s;        // q(s) = W_q s, eq. 61
      const Eigen::VectorXd k = options.w_key * s_i;        // k(s_i) = W_k s_i, eq. 61
      return q.dot(k) / std::sqrt(static_cast<double>(d));  // ⟨q, k⟩ / √d, eq. 61
    }
  }
  MNEMO_CHECK(false) << "unhandled SimilarityKernel " << static_cast<int>(options.kernel);
  return 0.0;
}

// Checks that the state dimension is the one the attention projections expect.
void RequireStateDim(Eigen::Index dim, const SimilarityOptions& options, std::string_view field) {
  if (options.kernel == SimilarityKernel::kAttention)
    RequireSize(dim, options.w_query.cols(), field);  // W_q, W_k ∈ R^{d×d_s}
}

// Finite inputs can still overflow (‖s − s_i‖² of entries near 1e160): refuse rather than
// return ±inf or NaN.
double RequireFiniteScore(double kappa, const SimilarityOptions& options, std::string_view field) {
  if (!std::isfinite(kappa))
    ThrowInvalid(field, std::string("similarity '") + ToString(options.kernel) +
                            "' overflowed (got " + FormatNumber(kappa) + "); rescale the states");
  return kappa;
}

}  // namespace

void SimilarityOptions::Validate() const {
  RequireInRange(alpha, 0.0, 1.0, "alpha");
  RequirePositive(eps, "eps");
  if (kernel != SimilarityKernel::kAttention) return;
  RequireNonEmpty(w_query.size(), "w_query");
  RequireNonEmpty(w_key.size(), "w_key");
  RequireSize(w_key.rows(), w_query.rows(), "w_key rows");  // same projection dimension d
  RequireSize(w_key.cols(), w_query.cols(), "w_key cols");  // same state dimension d_s
  RequireFinite(w_query, "w_query");
  RequireFinite(w_key, "w_key");
}

double Similarity(const Eigen::VectorXd& s,
                  const Eigen::VectorXd& s_i,
                  const SimilarityOptions& options) {
  options.Validate();
  RequireFinite(s, "s");
  RequireFinite(s_i, "s_i");
  RequireSize(s_i.size(), s.size(), "s_i");
  RequireStateDim(s.size(), options, "s");
  return RequireFiniteScore(Kernel(s, s_i, options), options, "s");
}

Eigen::VectorXd SimilarityScores(const Eigen::VectorXd& query,
                                 const Eigen::MatrixXd& keys,
                                 const SimilarityOptions& options) {
  options.Validate();
  RequireFinite(query, "query");
  RequireStateDim(query.size(), options, "query");
  const Eigen::Index m = keys.rows();
  Eigen::VectorXd scores(m);
  if (m == 0) return scores;  // empty trace: no scores
  RequireSize(keys.cols(), query.size(), "keys cols");
  RequireFinite(keys, "keys");
  Eigen::VectorXd key(keys.cols());
  for (Eigen::Index i = 0; i < m; ++i) {
    key = keys.row(i).transpose();                                                 // s_i
    scores(i) = RequireFiniteScore(Kernel(query, key, options), options, "keys");  // κ(s, s_i)
  }
  return scores;
}

const char* ToString(SimilarityKernel kernel) {
  switch (kernel) {
    case SimilarityKernel::kMixed:
      return "mixed";
    case SimilarityKernel::kCosine:
      return "cosine";
    case SimilarityKernel::kEuclidean:
      return "euclidean";
    case SimilarityKernel::kInverseDistance:
      return "inverse_distance";
    case SimilarityKernel::kAttention:
      return "attention";
  }
  MNEMO_CHECK(false) << "unhandled SimilarityKernel " << static_cast<int>(kernel);
  return "";
}

SimilarityKernel ParseSimilarityKernel(std::string_view name, std::string_view field) {
  for (SimilarityKernel kernel :
       {SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
        SimilarityKernel::kInverseDistance, SimilarityKernel::kAttention})
    if (name == ToString(kernel)) return kernel;
  ThrowInvalid(
      field, std::string("must be one of ") + kKernelNames + " (got '" + std::string(name) + "')");
}

}  // namespace mnemo
