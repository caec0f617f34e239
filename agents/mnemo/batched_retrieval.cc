#include "agents/mnemo/batched_retrieval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "agents/mnemo/float_checks.h"
#include "agents/mnemo/selection_loops.h"
#include "core/errors.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;

// Queries per GEMM block: S = K Q_block is M × kBlock (12.8 MB at M = 10⁵), so the score matrix
// never holds the whole batch.
constexpr Index kBlock = 32;
constexpr float kUnit = 0x1p-24f;   // u, the float32 unit roundoff
constexpr Index kSelectChunk = 16;  // items per group maximum of the phase-1 threshold

// (κ desc, logical index asc): reference/retrieval.h's strict total order.
bool Before(const RetrievalCandidate& a, const RetrievalCandidate& b) {
  return a.score > b.score || (a.score == b.score && a.logical < b.logical);
}

// The phase-2 score of one item, in double from the float-stored key (the reference's formulas).
// q: the query (double), q_sq = ‖q‖², att: W_kᵀ W_q q / √d (attention only).
RetrievalCandidate Rescore(const Eigen::MatrixXf& keys,
                           std::size_t slot,
                           const double* q,
                           double q_sq,
                           const double* att,
                           const SimilarityOptions& sim) {
  const Index d = keys.cols();
  const float* k = keys.data() + slot;  // row `slot`, stride M
  const Index stride = keys.rows();
  double dot = 0.0, k_sq = 0.0, dist_sq = 0.0;
  for (Index j = 0; j < d; ++j) {
    const double kj = k[j * stride];
    const double diff = q[j] - kj;
    dist_sq += diff * diff;                        // ‖s − s_i‖²
    k_sq += kj * kj;                               // ‖s_i‖²
    dot += (att != nullptr ? att[j] : q[j]) * kj;  // ⟨s, s_i⟩, or ⟨W_q s, W_k s_i⟩ / √d
  }
  RetrievalCandidate c;
  c.slot = static_cast<std::uint32_t>(slot);
  c.distance = std::sqrt(dist_sq);  // ‖s − s_i‖₂
  const double eps = sim.eps;
  const double q_norm = std::sqrt(q_sq), k_norm = std::sqrt(k_sq);
  switch (sim.kernel) {
    case SimilarityKernel::kEuclidean:
      c.score = -dist_sq;  // κ = −‖s − s_i‖², eq. 59
      break;
    case SimilarityKernel::kInverseDistance:
      c.score = 1.0 / (c.distance + eps);  // κ = 1 / (‖s − s_i‖ + ε), eq. 60
      break;
    case SimilarityKernel::kCosine:
      c.score = dot / (q_norm * k_norm + eps);  // cos, eq. 19
      break;
    case SimilarityKernel::kMixed: {
      const double cos = dot / (q_norm * k_norm + eps);                              // eq. 19
      const double proximity = 1.0 - c.distance / (std::max(q_norm, k_norm) + eps);  // eq. 19
      c.score = sim.alpha * cos + (1.0 - sim.alpha) * proximity;  // α cos + (1 − α) prox
      break;
    }
    case SimilarityKernel::kAttention:
      c.score = dot;  // ⟨W_q s, W_k s_i⟩ / √d = s_iᵀ (W_kᵀ W_q s / √d), eq. 61
      break;
  }
  return c;
}

// Phase 1 for one query: lo, hi (first m entries) hold an interval containing every κ_i (and its
// phase-2 value), from the GEMM column s = K q. g bounds the float error of the dot products as a
// multiple of ‖q‖ ‖k‖ (2 (d + 8) u ≥ 4 γ_d with margin for the norms' and this code's rounding).
// Each kernel writes the centre c̃_i into lo and the half-width w_i into hi, then [c̃ − w, c̃ + w].
// tmp is scratch (the mixed kernel's 1 / (max(‖q‖, ‖k‖) + ε)).
void ScoreIntervals(const GradientMemory& memory,
                    Index m,
                    const float* s_data,
                    double q_sq,
                    double att_norm,
                    const SimilarityOptions& sim,
                    Eigen::ArrayXf& lo_out,
                    Eigen::ArrayXf& hi_out,
                    Eigen::ArrayXf& tmp_out) {
  const Eigen::Map<const Eigen::ArrayXf> k_sq(memory.key_squared_norms(), m);
  const Eigen::Map<const Eigen::ArrayXf> k_norm(memory.key_norms(), m);
  const Eigen::Map<const Eigen::ArrayXf> s(s_data, m);  // qᵀk_i (or a(q)ᵀk_i), from the GEMM
  auto centre = lo_out.head(m);
  auto width = hi_out.head(m);
  auto tmp = tmp_out.head(m);
  const float g = 2.0f * static_cast<float>(memory.state_dim() + 8) * kUnit;
  const float slack = 32.0f * kUnit;  // absolute, for the bounded kernels' own rounding
  const auto nq = static_cast<float>(q_sq);
  const auto qn = static_cast<float>(std::sqrt(q_sq));
  const auto eps = static_cast<float>(sim.eps);
  switch (sim.kernel) {
    case SimilarityKernel::kEuclidean:
    case SimilarityKernel::kInverseDistance:
      // Both decrease with D = ‖q − k‖² = ‖q‖² + ‖k‖² − 2 qᵀk: select on −D. |error of D| ≤
      // g (‖q‖ + ‖k‖)² / 2 (2 γ_d ‖q‖ ‖k‖ from the product, a few u (‖q‖ + ‖k‖)² from the rest).
      // centre = −(nq + k_sq − 2 s), width = g (qn + k_norm)², then the same two lines as below,
      // in one vectorised loop (selection_loops.h).
      selection::EuclideanIntervals(s_data, memory.key_squared_norms(), memory.key_norms(),
                                    static_cast<std::size_t>(m), nq, qn, g, lo_out.data(),
                                    hi_out.data());
      return;
    case SimilarityKernel::kCosine:
      // cos = qᵀk / (‖q‖ ‖k‖ + ε): |error| ≤ γ_d ‖q‖ ‖k‖ / (‖q‖ ‖k‖ + ε) + a few u ≤ g + slack.
      centre = s / (qn * k_norm + eps);
      width.setConstant(g + slack);
      break;
    case SimilarityKernel::kMixed: {
      // α cos + (1 − α)(1 − ‖q − k‖ / (max(‖q‖, ‖k‖) + ε)). The cosine's error as above; with
      // D̃ = ‖q‖² + ‖k‖² − 2 qᵀk, |D − D̃| ≤ e = g (‖q‖ + ‖k‖)², and r = √max(D̃, 0):
      // |√D − r| ≤ min(√e, e / r) (√ is ½-Hölder, and |√D − √D̃| = |D − D̃| / (√D + √D̃)).
      const auto alpha = static_cast<float>(sim.alpha);
      const float sqrt_g = std::sqrt(g);
      tmp = 1.0f / (k_norm.max(qn) + eps);              // 1 / (max(‖q‖, ‖k‖) + ε)
      width = (nq + k_sq - 2.0f * s).max(0.0f).sqrt();  // r
      centre = alpha * (s / (qn * k_norm + eps)) + (1.0f - alpha) * (1.0f - width * tmp);
      width =
          alpha * g +
          (1.0f - alpha) * (sqrt_g * (qn + k_norm)).min(g * (qn + k_norm).square() / width) * tmp +
          slack;
      break;
    }
    case SimilarityKernel::kAttention: {
      // s = kᵀ float(W_kᵀ W_q q / √d): |error| ≤ (γ_d + u) ‖k‖ ‖W_kᵀ W_q q / √d‖.
      const auto an = static_cast<float>(att_norm);
      centre = s;
      width = g * an * k_norm + slack * s.abs();
      break;
    }
  }
  width = centre + width;          // hi = c̃ + w
  centre = 2.0f * centre - width;  // lo = c̃ − w (rounding covered by the margins above)
}

// w = softmax(a / c) over n entries with the largest exponent subtracted first (as the
// reference's ShiftedSoftmax).
void ShiftedSoftmax(const double* a, Index n, double c, double* w) {
  double a_max = -std::numeric_limits<double>::infinity();
  for (Index j = 0; j < n; ++j) a_max = std::max(a_max, a[j]);  // max_j a_j
  double sum = 0.0;
  for (Index j = 0; j < n; ++j) {
    w[j] = std::exp((a[j] - a_max) / c);  // ∈ [0, 1]
    sum += w[j];
  }
  for (Index j = 0; j < n; ++j) w[j] /= sum;  // sum ≥ 1
}

// The median of x[0..n) (n ≥ 1), the mean of the two middle values for even n; x is permuted.
double Median(double* x, Index n) {
  std::nth_element(x, x + n / 2, x + n);
  const double upper = x[n / 2];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(x, x + n / 2);
  return 0.5 * (lower + upper);
}

// w_i over the n selected items, from their κ_i (score) and ‖s − s_i‖ (dist) (reference
// NeighbourWeights).
void Weights(const double* score,
             const double* dist,
             Index n,
             const RetrievalOptions& options,
             RetrievalWorkspace& ws) {
  double* w = ws.weights.data();
  double* a = ws.exponents.data();
  const double tau = options.temperature;
  const double eps = options.similarity.eps;
  switch (options.weighting) {
    case Weighting::kSoftmax:
      ShiftedSoftmax(score, n, tau, w);  // w_i ∝ exp(κ_i / τ), eq. 58
      return;
    case Weighting::kExpDistance:
      for (Index j = 0; j < n; ++j) a[j] = -(1.0 - score[j]);  // −d_i, d_i = 1 − κ_i
      ShiftedSoftmax(a, n, tau, w);  // w_i ∝ exp(−(1 − κ_i) / τ), Alg. 3 line 15
      return;
    case Weighting::kMedianSoftmax: {
      double* d = ws.scratch.data();
      for (Index j = 0; j < n; ++j) d[j] = 1.0 - score[j];  // d_i = 1 − κ_i, (B3)
      const double median = std::max(Median(d, n), eps);    // floored at ε
      for (Index j = 0; j < n; ++j) a[j] = -(1.0 - score[j]);
      ShiftedSoftmax(a, n, median, w);  // w_i ∝ exp(−d_i / median), eq. 21
      return;
    }
    case Weighting::kInverseDistance: {
      double d_min = std::numeric_limits<double>::infinity();
      for (Index j = 0; j < n; ++j) d_min = std::min(d_min, dist[j]);  // min_j ‖s − s_j‖
      double sum = 0.0;
      for (Index j = 0; j < n; ++j) {
        w[j] = (d_min + eps) / (dist[j] + eps);  // ∝ 1 / (‖s − s_i‖ + ε), eq. 60, ∈ (0, 1]
        sum += w[j];
      }
      for (Index j = 0; j < n; ++j) w[j] /= sum;
      return;
    }
  }
  MNEMO_CHECK(false) << "unhandled Weighting " << static_cast<int>(options.weighting);
}

// Phase 2 for every item at once (k = m): the Rescore formulas, dimension-major so that the loops
// run over the items (contiguous in each key column) and vectorise. Writes κ_i into ws.score and
// ‖s − s_i‖ into ws.dist, slot order.
void RescoreAll(const Eigen::MatrixXf& keys,
                Index m,
                const double* q,
                double q_sq,
                const double* att,
                const SimilarityOptions& sim,
                RetrievalWorkspace& ws) {
  auto score = ws.score.head(m).array();  // accumulates ⟨s, s_i⟩ first
  auto dist = ws.dist.head(m).array();    // accumulates ‖s − s_i‖² first
  auto k_sq = ws.scratch.head(m).array();
  score.setZero();
  dist.setZero();
  k_sq.setZero();
  for (Index j = 0; j < keys.cols(); ++j) {
    const auto kj = keys.col(j).head(m).cast<double>().array();  // (s_i)_j for every i
    dist += (kj - q[j]).square();                                // ‖s − s_i‖²
    k_sq += kj.square();                                         // ‖s_i‖²
    score += kj * (att != nullptr ? att[j] : q[j]);  // ⟨s, s_i⟩ or ⟨W_q s, W_k s_i⟩/√d
  }
  const double eps = sim.eps;
  const double q_norm = std::sqrt(q_sq);
  switch (sim.kernel) {
    case SimilarityKernel::kEuclidean:
      score = -dist;  // κ = −‖s − s_i‖², eq. 59
      dist = dist.sqrt();
      return;
    case SimilarityKernel::kInverseDistance:
      dist = dist.sqrt();
      score = 1.0 / (dist + eps);  // κ = 1 / (‖s − s_i‖ + ε), eq. 60
      return;
    case SimilarityKernel::kCosine:
      dist = dist.sqrt();
      score = score / (q_norm * k_sq.sqrt() + eps);  // cos, eq. 19
      return;
    case SimilarityKernel::kMixed:
      dist = dist.sqrt();
      k_sq = k_sq.sqrt();  // ‖s_i‖
      score = sim.alpha * (score / (q_norm * k_sq + eps)) +
              (1.0 - sim.alpha) * (1.0 - dist / (k_sq.max(q_norm) + eps));  // eq. 19
      return;
    case SimilarityKernel::kAttention:
      dist = dist.sqrt();  // κ = ⟨W_q s, W_k s_i⟩ / √d, eq. 61, already in score
      return;
  }
}

template <typename Matrix>
void EnsureSize(Matrix& x, Index rows, Index cols) {
  if (x.rows() != rows || x.cols() != cols) x.resize(rows, cols);
}

}  // namespace

void RetrievalWorkspace::Reserve(Index capacity,
                                 Index state_dim,
                                 Index batch,
                                 std::size_t /*k_cap*/) {
  const Index block = std::min(batch, kBlock);
  if (scores.rows() < capacity || scores.cols() < block) scores.resize(capacity, block);
  EnsureSize(gemm_queries, state_dim, batch);
  EnsureSize(query, state_dim, batch);
  EnsureSize(attention, state_dim, batch);
  if (lo.size() < capacity) {
    lo.resize(capacity);
    hi.resize(capacity);
    tmp.resize(capacity);
    weights.resize(capacity);
    score.resize(capacity);
    dist.resize(capacity);
    exponents.resize(capacity);
    scratch.resize(capacity);
  }
  if (candidates.size() < static_cast<std::size_t>(capacity))
    candidates.resize(static_cast<std::size_t>(capacity));
  if (chunk_max.size() < static_cast<std::size_t>(capacity)) {
    chunk_max.resize(static_cast<std::size_t>(capacity));
    hits.resize(static_cast<std::size_t>(capacity));
  }
  gemm.Reserve(capacity, block, state_dim);  // the largest product: every m <= M fits
}

void RetrieveBatch(const GradientMemory& memory,
                   const Eigen::Ref<const Eigen::MatrixXf>& queries,
                   const RetrievalOptions& options,
                   RetrievalWorkspace& ws,
                   BatchRetrieval& out,
                   RetrievalDetail detail) {
  options.Validate();
  const SimilarityOptions& sim = options.similarity;
  const Index d = memory.state_dim();
  const Index d_a = memory.action_dim();
  const Index batch = queries.cols();
  RequireNonEmpty(batch, "queries cols");
  RequireSize(queries.rows(), d, "queries rows");
  const bool attention = sim.kernel == SimilarityKernel::kAttention;
  if (attention) RequireSize(d, sim.w_query.cols(), "queries rows (W_q cols)");
  RequireColumnsFloat32Safe(queries, "queries");

  const auto capacity = static_cast<Index>(memory.capacity());
  const std::size_t k_cap = NeighbourCount(memory.capacity(), options);
  ws.Reserve(capacity, d, batch, k_cap);
  EnsureSize(out.grad_hist, d_a, batch);
  EnsureSize(out.count, batch, 1);
  EnsureSize(out.candidates, batch, 1);
  EnsureSize(out.nearest_distance, batch, 1);
  EnsureSize(out.mean_distance, batch, 1);
  const bool neighbours = detail == RetrievalDetail::kNeighbours;
  if (neighbours) {
    EnsureSize(out.indices, static_cast<Index>(k_cap), batch);
    EnsureSize(out.scores, static_cast<Index>(k_cap), batch);
    EnsureSize(out.weights, static_cast<Index>(k_cap), batch);
    out.indices.setConstant(-1);
    out.scores.setZero();
    out.weights.setZero();
  }
  out.grad_hist.setZero();
  out.count.setZero();
  out.candidates.setZero();
  out.nearest_distance.setZero();
  out.mean_distance.setZero();

  const std::size_t m = memory.size();
  out.empty = (m == 0);
  if (m == 0) return;  // empty memory: ∇_hist = 0
  const auto mi = static_cast<Index>(m);
  const std::size_t k = NeighbourCount(m, options);  // |I_k(s)|, reference rule
  MNEMO_CHECK(k >= 1 && k <= m && k <= k_cap) << "k = " << k << " of m = " << m;
  const auto ki = static_cast<Index>(k);

  // The queries in double; for attention also a(s) = W_kᵀ (W_q s) / √d (eq. 61).
  for (Index b = 0; b < batch; ++b)
    for (Index j = 0; j < d; ++j) ws.query(j, b) = queries(j, b);
  if (attention) {
    const Index d_p = sim.w_query.rows();
    if (ws.projected.size() != d_p) ws.projected.resize(d_p);
    const double inv_sqrt_d = 1.0 / std::sqrt(static_cast<double>(d_p));
    for (Index b = 0; b < batch; ++b) {
      for (Index p = 0; p < d_p; ++p) {
        double acc = 0.0;
        for (Index j = 0; j < d; ++j) acc += sim.w_query(p, j) * ws.query(j, b);  // W_q s
        ws.projected(p) = acc;
      }
      for (Index j = 0; j < d; ++j) {
        double acc = 0.0;
        for (Index p = 0; p < d_p; ++p) acc += sim.w_key(p, j) * ws.projected(p);  // W_kᵀ W_q s
        ws.attention(j, b) = acc * inv_sqrt_d;
        ws.gemm_queries(j, b) = static_cast<float>(ws.attention(j, b));
      }
    }
  } else {
    ws.gemm_queries = queries;
  }

  const bool select = k < m;  // phase 1 only when some items are left out
  const Eigen::MatrixXf& values = memory.values();
  for (Index b0 = 0; b0 < batch; b0 += kBlock) {
    const Index nb = std::min(kBlock, batch - b0);
    if (select) {
      // S = K Q for this block: one GEMM, (m × d_s)(d_s × nb).
      nn::Gemm(nn::Trans::kNo, nn::Trans::kNo, memory.keys().topRows(mi),
               ws.gemm_queries.middleCols(b0, nb), 0.0f, ws.scores.topLeftCorner(mi, nb), ws.gemm);
    }
    for (Index bb = 0; bb < nb; ++bb) {
      const Index b = b0 + bb;
      const double* q = ws.query.col(b).data();
      const double q_sq = ws.query.col(b).squaredNorm();  // ‖s‖²
      const double* att = attention ? ws.attention.col(b).data() : nullptr;
      RetrievalCandidate* cand = ws.candidates.data();
      std::size_t n_cand = 0;
      if (select) {
        // Phase 1: intervals, a threshold L at most the k-th largest lo, candidates hi ≥ L.
        const double att_norm = attention ? ws.attention.col(b).norm() : 0.0;
        ScoreIntervals(memory, mi, ws.scores.col(bb).data(), q_sq, att_norm, sim, ws.lo, ws.hi,
                       ws.tmp);
        // L = the k-th largest lo, found in two steps. L′ = the k-th largest of the maxima of lo
        // over G >= k disjoint groups of about kSelectChunk items (i ≡ j mod G): k items (one in
        // each of k groups) have lo ≥ L′, so L′ <= L. Then L is the k-th largest of the few
        // lo ≥ L′. Both steps run over short arrays or vectorised passes.
        const Index chunks = std::min(mi, std::max(ki, (mi + kSelectChunk - 1) / kSelectChunk));
        float* pool = ws.chunk_max.data();
        selection::GroupMaxima(ws.lo.data(), static_cast<std::size_t>(mi),
                               static_cast<std::size_t>(chunks), pool);
        const float lower = selection::KthLargest(pool, static_cast<std::size_t>(chunks), k);  // L′
        // The lo ≥ L′, at least k of them.
        const auto pooled = static_cast<Index>(
            selection::CollectAtLeast(ws.lo.data(), static_cast<std::size_t>(mi), lower, pool));
        // L: k items have κ ≥ lo ≥ L
        const float threshold = selection::KthLargest(pool, static_cast<std::size_t>(pooled), k);
        const std::size_t hits = selection::CollectIndicesAtLeast(
            ws.hi.data(), static_cast<std::size_t>(mi), threshold, ws.hits.data());
        for (std::size_t h = 0; h < hits; ++h) {
          const std::size_t i = ws.hits[h];
          cand[n_cand] = Rescore(memory.keys(), i, q, q_sq, att, sim);
          cand[n_cand].logical = static_cast<std::uint32_t>(memory.Logical(i));
          ++n_cand;
        }
        MNEMO_CHECK(n_cand >= k) << n_cand << " candidates for k = " << k;
        // Phase 2: I_k(s) by (κ desc, logical asc), over the preallocated candidate buffer.
        if (n_cand > k) std::nth_element(cand, cand + k, cand + n_cand, Before);
        std::sort(cand, cand + k, Before);
      } else {
        // k = m: every item, vectorised; ranked only when the caller wants the neighbours.
        RescoreAll(memory.keys(), mi, q, q_sq, att, sim, ws);
        n_cand = m;
        if (neighbours) {
          for (std::size_t i = 0; i < m; ++i) {
            const auto ii = static_cast<Index>(i);
            cand[i].score = ws.score(ii);
            cand[i].distance = ws.dist(ii);
            cand[i].slot = static_cast<std::uint32_t>(i);
            cand[i].logical = static_cast<std::uint32_t>(memory.Logical(i));
          }
          std::sort(cand, cand + m, Before);
        }
      }
      // The selected items' κ and distances in rank order (slot order for an unranked k = m).
      const bool ranked = select || neighbours;
      if (ranked) {
        for (Index j = 0; j < ki; ++j) {
          ws.score(j) = cand[j].score;
          ws.dist(j) = cand[j].distance;
        }
      }
      Weights(ws.score.data(), ws.dist.data(), ki, options, ws);  // w_i, i ∈ I_k(s)
      const auto w = ws.weights.head(ki);
      const auto dist = ws.dist.head(ki);
      const double nearest = dist.minCoeff();  // min ‖s − s_i‖
      const double mean = w.dot(dist);         // Σ w_i ‖s − s_i‖
      for (Index c = 0; c < d_a; ++c) {
        double acc = 0.0;  // Σ w_i ∇_i, eq. 14 / 58
        if (ranked) {
          for (Index j = 0; j < ki; ++j) acc += w(j) * static_cast<double>(values(cand[j].slot, c));
        } else {
          acc = values.col(c).head(mi).cast<double>().dot(w);
        }
        out.grad_hist(c, b) = static_cast<float>(acc);
      }
      out.count(b) = static_cast<int>(k);
      out.candidates(b) = static_cast<int>(n_cand);
      out.nearest_distance(b) = static_cast<float>(nearest);
      out.mean_distance(b) = static_cast<float>(mean);
      if (neighbours) {
        for (Index j = 0; j < ki; ++j) {
          out.indices(j, b) = static_cast<int>(cand[j].logical);
          out.scores(j, b) = cand[j].score;
          out.weights(j, b) = w(j);
        }
      }
    }
  }
}

}  // namespace mnemo::batched
