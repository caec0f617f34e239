// Differential and property tests of the batched Mnemo-π kernels (agents/mnemo/batched_alignment.h)
// against reference/ called query by query in double on the same float inputs.
//
// Comparison: a batched value x matches the reference's y when |x − y| <= 1e-5 · max(1, |y|)
// (kTol, the rule of the Mnemo-G tests). Retrieved indices must be identical when the reference's
// top-(k+1) scores are separated (every consecutive gap > 1e-3 · max(1, |κ|)); near-tied queries
// are counted and left out of the aggregate comparison (the retrieval's own tests cover them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "agents/mnemo/batched_alignment.h"
#include "agents/mnemo/distribution_memory.h"
#include "core/errors.h"
#include "core/rng.h"
#include "reference/categorical_fusion.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/gaussian_w2.h"
#include "reference/retrieval.h"
#include "tests/agents/allocation_counting.h"
#include "tests/support/testing.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;

constexpr double kTol = 1e-5;

::testing::AssertionResult Close(double x, double y, const std::string& what) {
  if (std::abs(x - y) <= kTol * std::max(1.0, std::abs(y))) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << ": batched " << x << " vs reference " << y;
}

MatrixXf Normal(Index rows, Index cols, Rng& rng, double mean = 0.0, double scale = 1.0) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = static_cast<float>(mean + scale * rng.Normal());
  return x;
}

MatrixXf LogNormal(Index rows, Index cols, Rng& rng, double log_scale = 0.5) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = static_cast<float>(std::exp(log_scale * rng.Normal()));
  return x;
}

MatrixXf Probabilities(Index n, Index cols, Rng& rng, double spread = 1.0) {
  MatrixXf p(n, cols);
  for (Index b = 0; b < cols; ++b) {
    double sum = 0.0;
    for (Index i = 0; i < n; ++i)
      sum += (p(i, b) = static_cast<float>(std::exp(spread * rng.Normal())));
    for (Index i = 0; i < n; ++i) p(i, b) = static_cast<float>(p(i, b) / sum);
  }
  return p;
}

// Column b renormalised in double: the reference's precondition on float32 probabilities.
VectorXd Renormalised(const MatrixXf& p, Index b) {
  VectorXd x = p.col(b).cast<double>();
  return x / x.sum();
}

DiagGaussian Column(const MatrixXf& mean, const MatrixXf& std, Index b) {
  return DiagGaussian{mean.col(b).cast<double>(), std.col(b).cast<double>()};
}

// A Gaussian or categorical memory with random items and queries near some stored states.
struct Rig {
  DistributionMemory memory;
  MatrixXf queries;
  MatrixXd keys, values;  // logical order, double: the reference trace's items
};

Rig MakeRig(PolicyKind kind, Rng& rng, std::size_t capacity, Index pushes, Index batch) {
  const Index d = 5, d_a = kind == PolicyKind::kDiagGaussian ? 3 : 6;
  Rig rig{DistributionMemory(kind, d, d_a,
                             {.capacity = capacity, .eviction = Eviction::kFifo, .seed = 0}),
          MatrixXf(), MatrixXd(), MatrixXd()};
  const MatrixXf s = Normal(d, pushes, rng, 0.5);
  if (kind == PolicyKind::kDiagGaussian) {
    const MatrixXf mu = Normal(d_a, pushes, rng);
    const MatrixXf sigma = LogNormal(d_a, pushes, rng);
    rig.memory.Insert(s, mu, sigma);
  } else {
    rig.memory.Insert(s, Probabilities(d_a, pushes, rng));
  }
  rig.queries = Normal(d, batch, rng, 0.5);
  for (Index b = 0; b < batch; b += 3) {  // every third query: a stored state plus noise
    const auto i = static_cast<Index>(rng.Below(rig.memory.size()));
    rig.queries.col(b) =
        rig.memory.State(static_cast<std::size_t>(i)) + Normal(d, 1, rng, 0.0, 1e-2);
  }
  const auto m = static_cast<Index>(rig.memory.size());
  rig.keys.resize(m, d);
  rig.values.resize(m, rig.memory.items().action_dim());
  for (Index i = 0; i < m; ++i) {
    const auto slot = static_cast<Index>(rig.memory.items().Slot(static_cast<std::size_t>(i)));
    rig.keys.row(i) = rig.memory.items().keys().row(slot).cast<double>();
    rig.values.row(i) = rig.memory.items().values().row(slot).cast<double>();
  }
  return rig;
}

// Are the reference's top-(k+1) scores separated (so that the indices must agree exactly)?
bool Separated(const VectorXd& q, const Rig& rig, const RetrievalOptions& o, std::size_t k) {
  const VectorXd kappa = SimilarityScores(q, rig.keys, o.similarity);
  std::vector<double> sorted(kappa.data(), kappa.data() + kappa.size());
  std::sort(sorted.begin(), sorted.end(), std::greater<double>());
  const std::size_t last = std::min(k, sorted.size() - 1);
  for (std::size_t j = 0; j < last; ++j)
    if (!(sorted[j] - sorted[j + 1] > 1e-3 * std::max(1.0, std::abs(sorted[j])))) return false;
  return true;
}

std::vector<RetrievalOptions> SomeRetrievalOptions() {
  std::vector<RetrievalOptions> all;
  RetrievalOptions euclid;
  euclid.similarity.kernel = SimilarityKernel::kEuclidean;
  euclid.k = 8;
  all.push_back(euclid);
  RetrievalOptions mixed;  // eq. 19 with the median softmax of eq. 21 and eq. 20's k_t
  mixed.weighting = Weighting::kMedianSoftmax;
  mixed.k_min = 2;
  mixed.k_max = 12;
  all.push_back(mixed);
  RetrievalOptions line15;  // Alg. 3 line 15
  line15.weighting = Weighting::kExpDistance;
  line15.temperature = 0.2;
  line15.k = 5;
  all.push_back(line15);
  RetrievalOptions everything;  // eq. 58 over all items
  everything.temperature = 0.5;
  all.push_back(everything);
  return all;
}

// ---------------------------------------------------------------------------------------------
// Step 1: the history aggregate.

TEST(MnemoPiHistory, BarycentreMixtureAndLogDensityMatchTheReference) {
  Rng rng(101);
  int checked = 0, queries = 0;
  for (const RetrievalOptions& o : SomeRetrievalOptions()) {
    Rig rig = MakeRig(PolicyKind::kDiagGaussian, rng, 150, 220, 20);
    RetrievalWorkspace ws;
    HistoryBatch bary, mix;
    RetrieveHistoryBatch(rig.memory, rig.queries, o, HistoryForm::kBarycenter, ws, bary);
    RetrieveHistoryBatch(rig.memory, rig.queries, o, HistoryForm::kMixture, ws, mix);
    const MatrixXf actions = Normal(3, rig.queries.cols(), rng);
    Eigen::VectorXf log_bary, log_mix;
    HistoryLogDensityBatch(rig.memory, bary, actions, log_bary);
    HistoryLogDensityBatch(rig.memory, mix, actions, log_mix);
    const Index d_a = 3;
    for (Index b = 0; b < rig.queries.cols(); ++b) {
      SCOPED_TRACE("query " + std::to_string(b));
      ++queries;
      const VectorXd q = rig.queries.col(b).cast<double>();
      const RetrievalResult ref = Retrieve(q, rig.keys, rig.values, o);
      ASSERT_EQ(mix.retrieval.count(b), static_cast<int>(ref.indices.size()));
      if (!Separated(q, rig, o, ref.indices.size())) continue;
      ++checked;
      for (std::size_t j = 0; j < ref.indices.size(); ++j)
        ASSERT_EQ(mix.retrieval.indices(static_cast<Index>(j), b),
                  static_cast<int>(ref.indices[j]));
      std::vector<DiagGaussian> components;
      for (std::size_t i : ref.indices)
        components.push_back(
            DiagGaussian{rig.values.row(static_cast<Index>(i)).head(d_a).transpose(),
                         rig.values.row(static_cast<Index>(i)).tail(d_a).transpose()});
      const DiagGaussian barycentre = GaussianBarycenter(components, ref.weights);
      const GaussianMixture mixture =
          AggregateHistory(components, ref.weights, HistoryForm::kMixture);
      const VectorXd var = mixture.Variance();
      for (Index j = 0; j < d_a; ++j) {
        EXPECT_TRUE(Close(bary.mean(j, b), barycentre.mean(j), "barycentre mean"));
        EXPECT_TRUE(Close(bary.std(j, b), barycentre.std(j), "barycentre std"));
        EXPECT_TRUE(Close(mix.mean(j, b), mixture.Mean()(j), "mixture mean"));
        EXPECT_TRUE(Close(mix.std(j, b), std::sqrt(var(j)), "mixture std"));
      }
      const VectorXd a = actions.col(b).cast<double>();
      const double ref_bary = GaussianMixture{VectorXd::Ones(1), {barycentre}}.LogDensity(a);
      EXPECT_TRUE(Close(log_bary(b), ref_bary, "barycentre log-density"));
      EXPECT_TRUE(Close(log_mix(b), mixture.LogDensity(a), "mixture log-density"));
      EXPECT_TRUE(Close(bary.retrieval.mean_distance(b), mix.retrieval.mean_distance(b),
                        "retrieval distance"));
    }
  }
  EXPECT_GT(checked, queries / 2) << checked << " of " << queries;
}

TEST(MnemoPiHistory, CategoricalHistoryIsTheWeightedMeanOfTheRetrievedProbabilities) {
  Rng rng(102);
  int checked = 0;
  for (const RetrievalOptions& o : SomeRetrievalOptions()) {
    Rig rig = MakeRig(PolicyKind::kCategorical, rng, 120, 150, 16);
    RetrievalWorkspace ws;
    HistoryBatch hist;
    RetrieveHistoryBatch(rig.memory, rig.queries, o, HistoryForm::kBarycenter, ws, hist);
    const Eigen::VectorXi actions =
        Eigen::VectorXi::NullaryExpr(rig.queries.cols(), [&] { return int(rng.Below(6)); });
    Eigen::VectorXf log_p;
    HistoryLogDensityBatch(hist, actions, log_p);
    for (Index b = 0; b < rig.queries.cols(); ++b) {
      const VectorXd q = rig.queries.col(b).cast<double>();
      const RetrievalResult ref = Retrieve(q, rig.keys, rig.values, o);
      if (!Separated(q, rig, o, ref.indices.size())) continue;
      ++checked;
      for (Index i = 0; i < 6; ++i)
        EXPECT_TRUE(Close(hist.probs(i, b), ref.aggregate(i), "p_hist"));  // Σ w_i p_i
      EXPECT_TRUE(
          Close(log_p(b), std::log(ref.aggregate(actions(b)) / ref.aggregate.sum()), "log p_hist"));
    }
  }
  EXPECT_GT(checked, 20);
}

// ---------------------------------------------------------------------------------------------
// Step 2: the alignment of eq. 15, against reference/gaussian_prox.h.

HistoryBatch GaussianHistory(const MatrixXf& mean, const MatrixXf& std) {
  HistoryBatch h;
  h.kind = PolicyKind::kDiagGaussian;
  h.form = HistoryForm::kBarycenter;
  h.mean = mean;
  h.std = std;
  h.empty = false;
  return h;
}

HistoryBatch CategoricalHistory(const MatrixXf& probs) {
  HistoryBatch h;
  h.kind = PolicyKind::kCategorical;
  h.probs = probs;
  h.empty = false;
  return h;
}

void CheckProxAgainstReference(const MatrixXf& m_h,
                               const MatrixXf& s_h,
                               const MatrixXf& m_a,
                               const MatrixXf& s_a,
                               double rho,
                               ProxKL kl) {
  AlignmentWorkspace ws;
  AlignmentBatch out;
  AlignGaussianBatch(GaussianHistory(m_h, s_h), m_a, s_a, {.rho = rho, .kl = kl}, ws, out);
  ASSERT_EQ(out.failures, 0);
  EXPECT_FALSE(out.memory_off);
  for (Index b = 0; b < m_h.cols(); ++b) {
    SCOPED_TRACE("query " + std::to_string(b) + " rho " + std::to_string(rho));
    const DiagGaussian anchor = Column(m_a, s_a, b);
    const GaussianProxResult ref = GaussianProx(Column(m_h, s_h, b), anchor, rho, kl);
    ASSERT_TRUE(ref.converged) << ref.message;
    for (Index j = 0; j < m_h.rows(); ++j) {
      EXPECT_TRUE(Close(out.mean(j, b), ref.minimiser.mean(j), "mean"));
      EXPECT_TRUE(Close(out.std(j, b), ref.minimiser.std(j), "std"));
    }
    EXPECT_TRUE(Close(out.w2_squared(b), GaussianW2Squared(ref.minimiser, anchor), "W2²"));
    EXPECT_TRUE(Close(out.kl_align_theta(b), GaussianKL(ref.minimiser, anchor), "KL(align‖θ)"));
    EXPECT_TRUE(Close(out.kl_theta_align(b), GaussianKL(anchor, ref.minimiser), "KL(θ‖align)"));
  }
}

TEST(MnemoPiAlignment, ForwardClosedFormMatchesTheReferenceProx) {
  Rng rng(201);
  for (double rho : {1e-4, 1e-2, 0.3, 1.0, 7.0, 1e2, 1e4}) {
    const MatrixXf m_h = Normal(4, 12, rng), s_h = LogNormal(4, 12, rng, 1.0);
    const MatrixXf m_a = Normal(4, 12, rng), s_a = LogNormal(4, 12, rng, 1.0);
    CheckProxAgainstReference(m_h, s_h, m_a, s_a, rho, ProxKL::kForward);
  }
}

TEST(MnemoPiAlignment, ReverseRootFindMatchesTheReferenceProx) {
  Rng rng(202);
  for (double rho : {1e-3, 0.1, 1.0, 10.0, 1e3}) {
    const MatrixXf m_h = Normal(3, 8, rng, 0.0, 2.0), s_h = LogNormal(3, 8, rng, 1.0);
    const MatrixXf m_a = Normal(3, 8, rng), s_a = LogNormal(3, 8, rng, 1.0);
    CheckProxAgainstReference(m_h, s_h, m_a, s_a, rho, ProxKL::kReverse);
  }
  // The two-minima profiles of gaussian_prox.h (wide minimum wins; narrow minimum wins).
  MatrixXf m_h(1, 1), s_h(1, 1), m_a(1, 1), s_a(1, 1);
  m_h << 2.0f, s_h << 3.0f, m_a << 0.0f, s_a << 0.01f;
  CheckProxAgainstReference(m_h, s_h, m_a, s_a, 0.3, ProxKL::kReverse);
  m_h << 14.0f, s_h << 0.03f, m_a << 0.0f, s_a << 0.15f;
  CheckProxAgainstReference(m_h, s_h, m_a, s_a, 44.0, ProxKL::kReverse);
}

// ρ → ∞: π^align → π_θ. Forward, exactly: |m* − m_θ| = 2σ_θ²|m_h − m_θ|/(2σ_θ² + ρ) <= 2σ_θ²|δ|/ρ,
// and s* lies between s_h and s_θ with |s* − s_θ| shrinking; ρ = ∞ gives π_θ bit for bit.
TEST(MnemoPiAlignment, LargeRhoGivesTheCurrentPolicyAndInfiniteRhoIsExact) {
  Rng rng(203);
  const MatrixXf m_h = Normal(3, 10, rng), s_h = LogNormal(3, 10, rng);
  const MatrixXf m_a = Normal(3, 10, rng), s_a = LogNormal(3, 10, rng);
  const HistoryBatch hist = GaussianHistory(m_h, s_h);
  AlignmentWorkspace ws;
  AlignmentBatch out;
  for (ProxKL kl : {ProxKL::kForward, ProxKL::kReverse}) {
    double previous = std::numeric_limits<double>::infinity();
    for (double rho : {1e1, 1e3, 1e5, 1e7}) {
      AlignGaussianBatch(hist, m_a, s_a, {.rho = rho, .kl = kl}, ws, out);
      double worst = 0.0;
      for (Index b = 0; b < 10; ++b)
        for (Index j = 0; j < 3; ++j) {
          const double sa2 = double(s_a(j, b)) * s_a(j, b);
          const double delta = std::abs(double(m_h(j, b)) - m_a(j, b));
          if (kl == ProxKL::kForward) {  // the bound, plus the float rounding of the output
            EXPECT_LE(std::abs(out.mean(j, b) - m_a(j, b)),
                      2.0 * sa2 * delta / rho + 1e-7 * std::abs(m_a(j, b)));
          }
          worst = std::max(worst, std::abs(double(out.mean(j, b)) - m_a(j, b)) +
                                      std::abs(double(out.std(j, b)) - s_a(j, b)));
        }
      EXPECT_LE(worst, previous + 1e-6) << ToString(kl) << " rho " << rho;
      previous = worst;
    }
    EXPECT_LT(previous, 1e-5);
    AlignGaussianBatch(hist, m_a, s_a, {.rho = std::numeric_limits<double>::infinity(), .kl = kl},
                       ws, out);
    EXPECT_TRUE(out.memory_off);
    EXPECT_EQ(out.mean, m_a);
    EXPECT_EQ(out.std, s_a);
    EXPECT_TRUE(out.w2_squared.isZero(0.0f));
    EXPECT_TRUE(out.kl_align_theta.isZero(0.0f));
  }
}

// Categorical: the KKT certificate of the clip formula (alg3-fusion.md "X"): Σ p = 1 and, with
// I+ = {p > q}, I− = {p < q}, log(p_i/r_i) is one value λ on I+, λ + log 2/ρ on I−, and within
// [λ, λ + log 2/ρ] where p_i = q_i; and no nearby point of the simplex has a lower objective.
double CategoricalObjective(const VectorXd& p, const VectorXd& q, const VectorXd& r, double rho) {
  double l1 = 0.0, kl = 0.0;
  for (Index i = 0; i < p.size(); ++i) {
    l1 += std::abs(p(i) - q(i));
    if (p(i) > 0.0) kl += p(i) * std::log(p(i) / r(i));
  }
  return 0.5 * std::numbers::ln2 * l1 + rho * kl;  // OT_C + ρ KL(p ‖ r)
}

TEST(MnemoPiAlignment, CategoricalAlignmentSatisfiesTheKktConditionsAndIsTheMinimiser) {
  Rng rng(204);
  int both_sides = 0;
  for (int rep = 0; rep < 40; ++rep) {
    const auto n = static_cast<Index>(2 + rng.Below(8));
    const double rho = std::exp(rng.Uniform(std::log(0.05), std::log(20.0)));
    const MatrixXf q_f = Probabilities(n, 4, rng, 1.5), r_f = Probabilities(n, 4, rng, 1.5);
    AlignmentWorkspace ws;
    AlignmentBatch out;
    AlignCategoricalBatch(CategoricalHistory(q_f), r_f, {.rho = rho}, ws, out);
    for (Index b = 0; b < 4; ++b) {
      SCOPED_TRACE("rep " + std::to_string(rep) + " query " + std::to_string(b));
      const VectorXd q = Renormalised(q_f, b), r = Renormalised(r_f, b);
      const VectorXd p = out.probs.col(b).cast<double>();
      EXPECT_NEAR(p.sum(), 1.0, 1e-6);
      const double gap = std::numbers::ln2 / rho;  // log(Z/a) − log(Za)
      std::vector<double> above, below, equal;
      for (Index i = 0; i < n; ++i) {
        const double s = std::log(p(i) / r(i));
        if (p(i) > q(i) * (1 + 1e-5))
          above.push_back(s);
        else if (p(i) < q(i) * (1 - 1e-5))
          below.push_back(s);
        else
          equal.push_back(s);
      }
      const double tol = 2e-5;
      double lambda = above.empty() ? (below.empty() ? 0.0 : below[0] - gap) : above[0];
      for (double s : above) EXPECT_NEAR(s, lambda, tol);
      for (double s : below) EXPECT_NEAR(s, lambda + gap, tol);
      if (!above.empty() || !below.empty())
        for (double s : equal) {
          EXPECT_GE(s, lambda - tol);
          EXPECT_LE(s, lambda + gap + tol);
        }
      if (!above.empty() && !below.empty()) ++both_sides;
      // Minimality against nearby simplex points.
      const double f = CategoricalObjective(p, q, r, rho);
      for (int t = 0; t < 30; ++t) {
        VectorXd x = p;
        for (Index i = 0; i < n; ++i) x(i) *= std::exp(0.02 * rng.Normal());
        x /= x.sum();
        EXPECT_LE(f, CategoricalObjective(x, q, r, rho) + 1e-7);
      }
      // The diagnostics: OT_C = log 2 · (1 − Σ min(p, r)), KL(p ‖ r).
      double overlap = 0.0, kl = 0.0;
      for (Index i = 0; i < n; ++i) {
        overlap += std::min(p(i), r(i));
        kl += p(i) * std::log(p(i) / r(i));
      }
      EXPECT_NEAR(out.w2_squared(b), std::numbers::ln2 * (1.0 - overlap), 1e-6);
      EXPECT_NEAR(out.kl_align_theta(b), kl, 1e-5 * std::max(1.0, kl));
    }
  }
  EXPECT_GT(both_sides, 40);
}

// The ends of the categorical path: ρ → 0 gives p_hist, ρ → ∞ gives p_θ (|p_i − r_i| <=
// r_i (2^{1/ρ} − 1): p_i/r_i ∈ [Za, Z/a] and Z ∈ [a, 1/a]); ρ = ∞ is p_θ bit for bit.
TEST(MnemoPiAlignment, CategoricalEndsOfThePathAreHistoryAndCurrent) {
  Rng rng(205);
  const MatrixXf q = Probabilities(5, 8, rng), r = Probabilities(5, 8, rng);
  const HistoryBatch hist = CategoricalHistory(q);
  AlignmentWorkspace ws;
  AlignmentBatch out;
  AlignCategoricalBatch(hist, r, {.rho = 1e-3}, ws, out);
  for (Index b = 0; b < 8; ++b)
    for (Index i = 0; i < 5; ++i) EXPECT_NEAR(out.probs(i, b), Renormalised(q, b)(i), 1e-6);
  for (double rho : {10.0, 1e3, 1e5}) {
    AlignCategoricalBatch(hist, r, {.rho = rho}, ws, out);
    for (Index b = 0; b < 8; ++b)
      for (Index i = 0; i < 5; ++i)
        EXPECT_LE(std::abs(out.probs(i, b) - r(i, b)),
                  r(i, b) * (std::exp2(1.0 / rho) - 1.0) * (1 + 1e-6) + 1e-7);
  }
  AlignCategoricalBatch(hist, r, {.rho = std::numeric_limits<double>::infinity()}, ws, out);
  EXPECT_TRUE(out.memory_off);
  EXPECT_EQ(out.probs, r);
}

// ---------------------------------------------------------------------------------------------
// The literal forms of Alg. 3.

TEST(MnemoPiLiteral, CategoricalSinkhornFusionMatchesTheReference) {
  Rng rng(301);
  for (SinkhornDomain domain : {SinkhornDomain::kLog, SinkhornDomain::kPlain}) {
    for (double eps : {0.05, 0.2, 1.0}) {
      const MatrixXf p = Probabilities(6, 10, rng), p_hist = Probabilities(6, 10, rng);
      SinkhornOptions so;
      so.epsilon = eps;
      so.domain = domain;
      AlignmentWorkspace ws;
      AlignmentBatch out;
      Alg3CategoricalFuseBatch(CategoricalHistory(p_hist), p, so, ws, out);
      EXPECT_EQ(out.failures, 0);
      for (Index b = 0; b < 10; ++b) {
        const CategoricalFusionResult ref =
            CategoricalFuse(Renormalised(p, b), Renormalised(p_hist, b), so);
        ASSERT_TRUE(ref.ok()) << ref.message;
        for (Index i = 0; i < 6; ++i) EXPECT_TRUE(Close(out.probs(i, b), ref.fused(i), "p̃"));
        EXPECT_LE(out.sinkhorn_iterations, so.max_iter);
      }
    }
  }
}

// alg3-fusion.md C1's witness: ε = 0.01, p_t = (0.4, 0.3, 0.2, 0.1), p_hist = (0.1, 0.2, 0.3, 0.4)
// gives p̃ → (2/15, 1/5, 31/120, 49/120) (the ε → 0 formula of the note), which is eq. 15's
// alignment for no ρ: p̃_0/p_t,0 = 1/3 and p̃_3/p_t,3 = 49/12 on the same side {p̃ > p_hist}.
TEST(MnemoPiLiteral, CategoricalFusionWitnessIsOffThePath) {
  MatrixXf p(4, 1), q(4, 1);
  p << 0.4f, 0.3f, 0.2f, 0.1f;
  q << 0.1f, 0.2f, 0.3f, 0.4f;
  SinkhornOptions so;
  so.epsilon = 0.01;
  AlignmentWorkspace ws;
  AlignmentBatch out;
  Alg3CategoricalFuseBatch(CategoricalHistory(q), p, so, ws, out);
  const double expected[] = {2.0 / 15, 1.0 / 5, 31.0 / 120, 49.0 / 120};
  for (Index i = 0; i < 4; ++i) EXPECT_NEAR(out.probs(i, 0), expected[i], 1e-4);
  EXPECT_GT(out.probs(0, 0), q(0));
  EXPECT_GT(out.probs(3, 0), q(3));
  EXPECT_GT(out.probs(3, 0) / p(3) - out.probs(0, 0) / p(0), 3.0);  // two ratios on one side
}

TEST(MnemoPiLiteral, GaussianSampleFusionMatchesTheReferenceWithTheSameRng) {
  Rng data(302);
  for (SampleTransport transport :
       {SampleTransport::kAsWritten, SampleTransport::kBarycentricProjection}) {
    const MatrixXf m_h = Normal(2, 4, data), s_h = LogNormal(2, 4, data);
    const MatrixXf m_a = Normal(2, 4, data), s_a = LogNormal(2, 4, data);
    SampleFusionOptions o;
    o.samples = 24;
    o.fusion.transport = transport;
    o.fusion.sinkhorn.epsilon = 2.0;  // against costs ‖a − b‖² of order 1–10
    o.fusion.sinkhorn.max_iter = 5000;
    Rng mine(7), theirs(7);
    AlignmentWorkspace ws;
    AlignmentBatch out;
    Alg3GaussianSampleFuseBatch(GaussianHistory(m_h, s_h), m_a, s_a, o, mine, ws, out);
    EXPECT_EQ(out.failures, 0);
    for (Index b = 0; b < 4; ++b) {
      const GaussianSampleFusionResult ref =
          GaussianSampleFuse(Column(m_a, s_a, b), Column(m_h, s_h, b), o.samples, theirs, o.fusion);
      ASSERT_TRUE(ref.ok()) << ref.message;
      for (Index j = 0; j < 2; ++j) {
        EXPECT_TRUE(Close(out.mean(j, b), ref.fused.mean(j), "μ̃"));
        EXPECT_TRUE(Close(out.std(j, b), ref.fused.std(j), "σ̃"));
      }
      const DiagGaussian anchor = Column(m_a, s_a, b);
      EXPECT_TRUE(Close(out.w2_squared(b), GaussianW2Squared(ref.fused, anchor), "W2²"));
      EXPECT_TRUE(Close(out.kl_align_theta(b), GaussianKL(ref.fused, anchor), "KL"));
    }
    EXPECT_EQ(mine, theirs);  // the same draws, in the same order
  }
}

// ---------------------------------------------------------------------------------------------
// Empty memory ⇒ π^align = π_θ (the PPO glue's "no memory ⇒ plain PPO").

TEST(MnemoPiAlignment, EmptyMemoryGivesTheCurrentPolicyBitForBitInEveryForm) {
  Rng rng(401);
  DistributionMemory gaussian(PolicyKind::kDiagGaussian, 4, 2, {.capacity = 16});
  DistributionMemory categorical(PolicyKind::kCategorical, 4, 3, {.capacity = 16});
  const MatrixXf queries = Normal(4, 5, rng);
  const MatrixXf m_a = Normal(2, 5, rng), s_a = LogNormal(2, 5, rng);
  const MatrixXf p_a = Probabilities(3, 5, rng);
  RetrievalWorkspace rws;
  AlignmentWorkspace ws;
  AlignmentBatch out;
  for (HistoryForm form : {HistoryForm::kBarycenter, HistoryForm::kMixture}) {
    HistoryBatch h;
    RetrieveHistoryBatch(gaussian, queries, {}, form, rws, h);
    ASSERT_TRUE(h.empty);
    EXPECT_TRUE(h.retrieval.count.isZero());
    for (ProxKL kl : {ProxKL::kForward, ProxKL::kReverse}) {
      AlignGaussianBatch(h, m_a, s_a, {.rho = 1.0, .kl = kl}, ws, out);
      EXPECT_TRUE(out.memory_off);
      EXPECT_EQ(out.mean, m_a);
      EXPECT_EQ(out.std, s_a);
      EXPECT_TRUE(out.w2_squared.isZero(0.0f));
      EXPECT_TRUE(out.kl_theta_align.isZero(0.0f));
    }
    Rng sampler(1);
    Alg3GaussianSampleFuseBatch(h, m_a, s_a, {}, sampler, ws, out);
    EXPECT_TRUE(out.memory_off);
    EXPECT_EQ(out.mean, m_a);
    EXPECT_EQ(sampler, Rng(1));  // nothing drawn
    Eigen::VectorXf lp;
    testing::ExpectThrowsNaming([&] { HistoryLogDensityBatch(gaussian, h, m_a, lp); }, "history",
                                "empty");
  }
  HistoryBatch h;
  RetrieveHistoryBatch(categorical, queries, {}, HistoryForm::kBarycenter, rws, h);
  ASSERT_TRUE(h.empty);
  AlignCategoricalBatch(h, p_a, {}, ws, out);
  EXPECT_TRUE(out.memory_off);
  EXPECT_EQ(out.probs, p_a);
  Alg3CategoricalFuseBatch(h, p_a, {}, ws, out);
  EXPECT_TRUE(out.memory_off);
  EXPECT_EQ(out.probs, p_a);
}

// The whole step (retrieval, barycentre, forward alignment) allocates nothing after warm-up, in
// every form.
TEST(MnemoPiAlignment, NoAllocationAfterWarmUp) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  Rng rng(402);
  Rig g = MakeRig(PolicyKind::kDiagGaussian, rng, 300, 400, 32);
  Rig c = MakeRig(PolicyKind::kCategorical, rng, 300, 400, 32);
  const MatrixXf m_a = Normal(3, 32, rng), s_a = LogNormal(3, 32, rng);
  const MatrixXf p_a = Probabilities(6, 32, rng);
  RetrievalOptions o;
  o.k = 16;
  RetrievalWorkspace rws;
  AlignmentWorkspace ws;
  HistoryBatch hg, hm, hc;
  AlignmentBatch out;
  Eigen::VectorXf lp;
  SampleFusionOptions so;
  so.samples = 8;
  Rng sampler(3);
  const auto step = [&] {
    RetrieveHistoryBatch(g.memory, g.queries, o, HistoryForm::kBarycenter, rws, hg);
    RetrieveHistoryBatch(g.memory, g.queries, o, HistoryForm::kMixture, rws, hm);
    HistoryLogDensityBatch(g.memory, hm, m_a, lp);
    AlignGaussianBatch(hg, m_a, s_a, {.rho = 0.5}, ws, out);
    AlignGaussianBatch(hg, m_a, s_a, {.rho = 0.5, .kl = ProxKL::kReverse}, ws, out);
    Alg3GaussianSampleFuseBatch(hg, m_a, s_a, so, sampler, ws, out);
    RetrieveHistoryBatch(c.memory, c.queries, o, HistoryForm::kBarycenter, rws, hc);
    AlignCategoricalBatch(hc, p_a, {.rho = 0.5}, ws, out);
    Alg3CategoricalFuseBatch(hc, p_a, {}, ws, out);
  };
  step();  // warm-up
  EXPECT_EQ(mnemo::testing::CountAllocations(step), 0);
}

TEST(MnemoPiAlignment, BadInputsAreRefusedNamingTheField) {
  Rng rng(403);
  const MatrixXf m = Normal(2, 3, rng), s = LogNormal(2, 3, rng);
  const MatrixXf p = Probabilities(3, 3, rng);
  const HistoryBatch gh = GaussianHistory(m, s);
  const HistoryBatch ch = CategoricalHistory(p);
  AlignmentWorkspace ws;
  AlignmentBatch out;
  testing::ExpectThrowsNaming([&] { AlignGaussianBatch(gh, m, s, {.rho = 0.0}, ws, out); },
                              "alignment.rho", "0");
  testing::ExpectThrowsNaming(
      [&] {
        AlignGaussianBatch(gh, m, s, {.rho = std::numeric_limits<double>::quiet_NaN()}, ws, out);
      },
      "alignment.rho");
  MatrixXf bad_s = s;
  bad_s(1, 2) = 0.0f;
  testing::ExpectThrowsNaming([&] { AlignGaussianBatch(gh, m, bad_s, {}, ws, out); }, "std_theta",
                              "column 2 row 1");
  testing::ExpectThrowsNaming([&] { AlignGaussianBatch(ch, m, s, {}, ws, out); }, "history");
  HistoryBatch mixture = gh;
  mixture.form = HistoryForm::kMixture;
  testing::ExpectThrowsNaming([&] { AlignGaussianBatch(mixture, m, s, {}, ws, out); }, "history",
                              "mixture");
  testing::ExpectThrowsNaming(
      [&] { AlignGaussianBatch(gh, m.leftCols(2), s.leftCols(2), {}, ws, out); },
      "history cols (mean_theta cols)");
  testing::ExpectThrowsNaming(
      [&] { AlignCategoricalBatch(ch, p, {.kl = ProxKL::kReverse}, ws, out); }, "alignment.kl");
  MatrixXf bad_p = p;
  bad_p(0, 1) += 0.1f;
  testing::ExpectThrowsNaming([&] { AlignCategoricalBatch(ch, bad_p, {}, ws, out); }, "probs_theta",
                              "sum");
  SinkhornOptions bad_sinkhorn;
  bad_sinkhorn.epsilon = -1.0;
  testing::ExpectThrowsNaming([&] { Alg3CategoricalFuseBatch(ch, p, bad_sinkhorn, ws, out); },
                              "epsilon");
  SampleFusionOptions so;
  so.samples = 1;
  Rng r(1);
  testing::ExpectThrowsNaming([&] { Alg3GaussianSampleFuseBatch(gh, m, s, so, r, ws, out); },
                              "sample_fusion.samples", "1");
}

}  // namespace
}  // namespace mnemo::batched
