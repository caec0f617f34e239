#include "reference/retrieval.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/errors.h"

namespace mnemo {
namespace {

constexpr const char* kWeightingNames = "softmax, median_softmax, exp_distance, inverse_distance";

// ⌊√m⌋, exactly (the double square root is corrected by integer comparisons).
std::size_t FloorSqrt(std::size_t m) {
  auto r = static_cast<std::size_t>(std::sqrt(static_cast<double>(m)));
  while (r > 0 && r > m / r) --r;      // r² > m
  while ((r + 1) <= m / (r + 1)) ++r;  // (r + 1)² <= m
  return r;
}

// median of x (non-empty); the mean of the two middle values for an even count.
double Median(Eigen::VectorXd x) {
  const auto n = static_cast<std::size_t>(x.size());
  double* begin = x.data();
  double* end = begin + n;
  std::nth_element(begin, begin + n / 2, end);
  const double upper = begin[n / 2];  // the (n/2)-th order statistic (0-based)
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(begin, begin + n / 2);  // the (n/2 − 1)-th
  return 0.5 * (lower + upper);
}

// w_i = exp((a_i − max_j a_j) / c) / Σ_l exp((a_l − max_j a_j) / c), c > 0: the softmax of a_i / c
// with the largest exponent subtracted. The difference is taken before dividing by c so that a
// tiny c cannot turn a_i / c into ±inf (and inf − inf into NaN).
Eigen::VectorXd ShiftedSoftmax(const Eigen::VectorXd& a, double c) {
  const double a_max = a.maxCoeff();  // max_j a_j
  // std::exp entry by entry: Eigen 3.4's vectorised exp returns ~5.6e-309 instead of 0 below −708
  const Eigen::VectorXd e = ((a.array() - a_max) / c)
                                .unaryExpr([](double x) { return std::exp(x); })
                                .matrix();  // ∈ [0, 1]
  return e / e.sum();                       // normalise; sum >= 1
}

}  // namespace

void RetrievalOptions::Validate() const {
  similarity.Validate();
  RequirePositive(temperature, "temperature");
  if (k_max > 0 && k_min > k_max)
    ThrowInvalid("k_min", "must be <= k_max = " + std::to_string(k_max) + " (got " +
                              std::to_string(k_min) + ")");
}

std::size_t AdaptiveK(std::size_t m, std::size_t k_min, std::size_t k_max) {
  if (k_max == 0) ThrowInvalid("k_max", "must be > 0 for the adaptive k of eq. 20 (got 0)");
  if (k_min > k_max)
    ThrowInvalid("k_min", "must be <= k_max = " + std::to_string(k_max) + " (got " +
                              std::to_string(k_min) + ")");
  const std::size_t k_t = std::min(k_max, std::max(k_min, FloorSqrt(m)));  // eq. 20
  return std::min(k_t, m);  // never more neighbours than items
}

std::size_t NeighbourCount(std::size_t m, const RetrievalOptions& options) {
  options.Validate();
  if (options.k_max > 0) return AdaptiveK(m, options.k_min, options.k_max);  // k_t, eq. 20
  if (options.k == 0) return m;                                              // all items
  return std::min(options.k, m);                                             // fixed top-k
}

Eigen::VectorXd NeighbourWeights(const Eigen::VectorXd& scores,
                                 const Eigen::VectorXd& distances,
                                 const RetrievalOptions& options) {
  options.Validate();
  RequireFinite(scores, "scores");
  if (options.weighting == Weighting::kInverseDistance) {
    RequireSize(distances.size(), scores.size(), "distances");
    RequireAllNonNegative(distances, "distances");
  }
  const Eigen::Index n = scores.size();
  if (n == 0) return Eigen::VectorXd();  // no neighbours, no weights
  const double tau = options.temperature;
  const double eps = options.similarity.eps;
  switch (options.weighting) {
    case Weighting::kSoftmax:
      return ShiftedSoftmax(scores, tau);  // w_i ∝ exp(κ_i / τ), eq. 58
    case Weighting::kExpDistance: {
      const Eigen::VectorXd d = (1.0 - scores.array()).matrix();  // d_i = 1 − κ_i
      return ShiftedSoftmax(-d, tau);  // w_i ∝ exp(−(1 − κ_i) / τ), Alg. 3 line 15
    }
    case Weighting::kMedianSoftmax: {
      const Eigen::VectorXd d = (1.0 - scores.array()).matrix();  // d_i = 1 − sim(s, s_i), (B3)
      const double median = std::max(Median(d), eps);  // median_{j∈N_k} d_j, floored at ε
      return ShiftedSoftmax(-d, median);               // w_i ∝ exp(−d_i / median), eq. 21
    }
    case Weighting::kInverseDistance: {
      const double d_min = distances.minCoeff();  // min_j ‖s − s_j‖
      // w_i ∝ 1 / (‖s − s_i‖ + ε), eq. 60, scaled by (d_min + ε) so that every term is in (0, 1]
      const Eigen::VectorXd r = ((d_min + eps) / (distances.array() + eps)).matrix();
      return r / r.sum();  // normalise; sum >= 1
    }
  }
  MNEMO_CHECK(false) << "unhandled Weighting " << static_cast<int>(options.weighting);
  return Eigen::VectorXd();
}

RetrievalResult Retrieve(const Eigen::VectorXd& query,
                         const Eigen::MatrixXd& keys,
                         const Eigen::MatrixXd& values,
                         const RetrievalOptions& options) {
  options.Validate();
  RequireSize(values.rows(), keys.rows(), "values rows");  // one signal ξ_i per state s_i
  RequireFinite(values, "values");
  const Eigen::VectorXd kappa = SimilarityScores(query, keys, options.similarity);  // κ_i
  const auto m = static_cast<std::size_t>(keys.rows());
  const std::size_t k = NeighbourCount(m, options);  // |I_k(s)|
  MNEMO_CHECK(k <= m && (m == 0 || k >= 1)) << "k = " << k << " of m = " << m;

  // I_k(s): the k highest scores, ties broken by the lower index (a strict total order).
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  const auto before = [&kappa](std::size_t a, std::size_t b) {
    const double ka = kappa(static_cast<Eigen::Index>(a));
    const double kb = kappa(static_cast<Eigen::Index>(b));
    return ka > kb || (ka == kb && a < b);
  };
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
                    before);
  order.resize(k);

  RetrievalResult result;
  result.empty = (m == 0);
  result.scores.resize(static_cast<Eigen::Index>(k));
  Eigen::VectorXd distances;
  if (options.weighting == Weighting::kInverseDistance)
    distances.resize(static_cast<Eigen::Index>(k));
  for (std::size_t j = 0; j < k; ++j) {
    const auto i = static_cast<Eigen::Index>(order[j]);
    result.scores(static_cast<Eigen::Index>(j)) = kappa(i);  // κ_i, i ∈ I_k(s)
    if (distances.size() > 0)
      distances(static_cast<Eigen::Index>(j)) =
          (query - keys.row(i).transpose()).norm();  // ‖s − s_i‖₂, eq. 60
  }
  result.weights = NeighbourWeights(result.scores, distances, options);  // w_i, i ∈ I_k(s)
  result.aggregate = Eigen::VectorXd::Zero(values.cols());
  for (std::size_t j = 0; j < k; ++j)
    result.aggregate += result.weights(static_cast<Eigen::Index>(j)) *
                        values.row(static_cast<Eigen::Index>(order[j])).transpose();  // Σ w_i ξ_i
  result.indices = std::move(order);
  return result;
}

const char* ToString(Weighting weighting) {
  switch (weighting) {
    case Weighting::kSoftmax:
      return "softmax";
    case Weighting::kMedianSoftmax:
      return "median_softmax";
    case Weighting::kExpDistance:
      return "exp_distance";
    case Weighting::kInverseDistance:
      return "inverse_distance";
  }
  MNEMO_CHECK(false) << "unhandled Weighting " << static_cast<int>(weighting);
  return "";
}

Weighting ParseWeighting(std::string_view name, std::string_view field) {
  for (Weighting weighting : {Weighting::kSoftmax, Weighting::kMedianSoftmax,
                              Weighting::kExpDistance, Weighting::kInverseDistance})
    if (name == ToString(weighting)) return weighting;
  ThrowInvalid(field, std::string("must be one of ") + kWeightingNames + " (got '" +
                          std::string(name) + "')");
}

}  // namespace mnemo
