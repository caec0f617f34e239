// Differential tests of the batched float32 retrieval (agents/mnemo/batched_retrieval.h) against
// reference/retrieval.h called query by query in double on the same, float-representable, inputs.
//
// Comparison: a batched value x matches the reference's y when |x − y| <= 1e-5 · max(1, |y|)
// (kRetrievalTol). Indices: when the reference's top-(k+1) scores are separated — every consecutive
// gap of the sorted scores among the first k+1 is > 1e-3 · max(1, |κ|) (kSeparation) — the
// retrieved indices must be IDENTICAL, in order. Otherwise they may differ only among near-tied
// items: an index in one set and not the other has |κ − κ_(k)| within the band, and a position
// where the orders differ holds two scores within the band.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "agents/mnemo/batched_fusion.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/gradient_memory.h"
#include "core/errors.h"
#include "core/float32.h"
#include "core/rng.h"
#include "reference/adaptive_gate.h"
#include "reference/retrieval.h"
#include "tests/support/testing.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;

constexpr double kRetrievalTol = 1e-5;
constexpr double kSeparation = 1e-3;

double Band(double y) {
  return kSeparation * std::max(1.0, std::abs(y));
}

::testing::AssertionResult RetrievalClose(double x, double y, const std::string& what) {
  if (std::abs(x - y) <= kRetrievalTol * std::max(1.0, std::abs(y)))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << ": batched " << x << " vs reference " << y;
}

// The memory's items in logical order, in double: the reference trace's keys and values.
MatrixXd LogicalKeys(const GradientMemory& memory) {
  MatrixXd keys(static_cast<Index>(memory.size()), memory.state_dim());
  for (std::size_t i = 0; i < memory.size(); ++i)
    keys.row(static_cast<Index>(i)) =
        memory.keys().row(static_cast<Index>(memory.Slot(i))).cast<double>();
  return keys;
}
MatrixXd LogicalValues(const GradientMemory& memory) {
  MatrixXd values(static_cast<Index>(memory.size()), memory.action_dim());
  for (std::size_t i = 0; i < memory.size(); ++i)
    values.row(static_cast<Index>(i)) =
        memory.values().row(static_cast<Index>(memory.Slot(i))).cast<double>();
  return values;
}

MatrixXf Gaussian(Index rows, Index cols, double mean, double scale, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = static_cast<float>(mean + scale * rng.Normal());
  return x;
}

struct Tally {
  int queries = 0;
  int separated = 0;  // queries checked for identical indices
};

// Runs the batched retrieval and checks every query against the reference.
void CheckAgainstReference(const GradientMemory& memory,
                           const MatrixXf& queries,
                           const RetrievalOptions& options,
                           Tally& tally,
                           const std::string& label) {
  RetrievalWorkspace ws;
  BatchRetrieval out;
  RetrieveBatch(memory, queries, options, ws, out, RetrievalDetail::kNeighbours);
  const MatrixXd keys = LogicalKeys(memory);
  const MatrixXd values = LogicalValues(memory);
  const auto m = memory.size();
  for (Index b = 0; b < queries.cols(); ++b) {
    SCOPED_TRACE(label + " query " + std::to_string(b));
    const VectorXd q = queries.col(b).cast<double>();
    const RetrievalResult ref = Retrieve(q, keys, values, options);
    const auto k = ref.indices.size();
    ++tally.queries;
    ASSERT_EQ(out.count(b), static_cast<int>(k));
    ASSERT_EQ(out.empty, ref.empty);
    std::vector<std::size_t> mine(k);
    for (std::size_t j = 0; j < k; ++j) {
      ASSERT_GE(out.indices(static_cast<Index>(j), b), 0);
      mine[j] = static_cast<std::size_t>(out.indices(static_cast<Index>(j), b));
    }
    for (Index j = static_cast<Index>(k); j < out.indices.rows(); ++j)
      EXPECT_EQ(out.indices(j, b), -1);
    if (k == 0) {
      EXPECT_TRUE(out.grad_hist.col(b).isZero(0.0f));
      continue;
    }
    // The reference's scores of every item, sorted decreasingly.
    const VectorXd kappa = SimilarityScores(q, keys, options.similarity);
    std::vector<double> sorted(kappa.data(), kappa.data() + kappa.size());
    std::sort(sorted.begin(), sorted.end(), std::greater<double>());
    const std::size_t last = std::min(k, m - 1);  // compare ranks 0..k (the boundary if k < m)
    bool separated = true;
    for (std::size_t j = 0; j < last; ++j)
      if (!(sorted[j] - sorted[j + 1] > Band(sorted[j]))) separated = false;
    // My scores are the reference's κ of my indices.
    for (std::size_t j = 0; j < k; ++j)
      EXPECT_TRUE(RetrievalClose(out.scores(static_cast<Index>(j), b),
                                 kappa(static_cast<Index>(mine[j])), "score " + std::to_string(j)));
    if (separated) {
      ++tally.separated;
      ASSERT_EQ(mine, ref.indices) << "separated scores, different indices";
    } else {
      const double kth = sorted[k - 1];
      std::set<std::size_t> a(mine.begin(), mine.end()), r(ref.indices.begin(), ref.indices.end());
      for (std::size_t i : mine) {
        if (!r.count(i)) {
          EXPECT_LE(std::abs(kappa(static_cast<Index>(i)) - kth), Band(kth)) << "extra " << i;
        }
      }
      for (std::size_t i : ref.indices) {
        if (!a.count(i)) {
          EXPECT_LE(std::abs(kappa(static_cast<Index>(i)) - kth), Band(kth)) << "missing " << i;
        }
      }
      for (std::size_t j = 0; j < k; ++j) {
        if (mine[j] != ref.indices[j]) {
          EXPECT_LE(std::abs(kappa(static_cast<Index>(mine[j])) -
                             kappa(static_cast<Index>(ref.indices[j]))),
                    Band(kappa(static_cast<Index>(ref.indices[j]))))
              << "rank " << j;
        }
      }
    }
    // Weights and ∇_hist against the reference's formulas on MY neighbour set (the reference's
    // own set when they agree, which the separated branch has asserted).
    VectorXd scores(static_cast<Index>(k)), dist(static_cast<Index>(k));
    for (std::size_t j = 0; j < k; ++j) {
      const auto i = static_cast<Index>(mine[j]);
      scores(static_cast<Index>(j)) = kappa(i);
      dist(static_cast<Index>(j)) = (q - keys.row(i).transpose()).norm();
    }
    const VectorXd w = NeighbourWeights(scores, dist, options);
    VectorXd aggregate = VectorXd::Zero(values.cols());
    for (std::size_t j = 0; j < k; ++j)
      aggregate += w(static_cast<Index>(j)) * values.row(static_cast<Index>(mine[j])).transpose();
    if (mine == ref.indices) {
      for (Index c = 0; c < values.cols(); ++c)
        EXPECT_TRUE(RetrievalClose(ref.aggregate(c), aggregate(c), "reference self-check"));
    }
    for (std::size_t j = 0; j < k; ++j)
      EXPECT_TRUE(RetrievalClose(out.weights(static_cast<Index>(j), b), w(static_cast<Index>(j)),
                                 "weight " + std::to_string(j)));
    for (Index c = 0; c < values.cols(); ++c)
      EXPECT_TRUE(
          RetrievalClose(out.grad_hist(c, b), aggregate(c), "grad_hist " + std::to_string(c)));
    EXPECT_TRUE(RetrievalClose(out.nearest_distance(b), dist.minCoeff(), "nearest_distance"));
    EXPECT_TRUE(RetrievalClose(out.mean_distance(b), w.dot(dist), "mean_distance"));
    EXPECT_GE(out.candidates(b), out.count(b));
  }
}

// A random memory: keys with an offset (so that ‖q‖² + ‖k‖² − 2 qᵀk cancels) and queries of which
// some are near-duplicates of stored keys.
struct Instance {
  GradientMemory memory;
  MatrixXf queries;
};

Instance RandomInstance(Rng& rng, Eviction eviction) {
  const auto d = static_cast<Index>(1 + rng.Below(12));
  const auto d_a = static_cast<Index>(1 + rng.Below(4));
  EvolutionTraceOptions trace;
  trace.capacity = 1 + rng.Below(200);
  trace.eviction = eviction;
  trace.seed = rng.Next();
  Instance inst{GradientMemory(d, d_a, trace), MatrixXf()};
  const double offset = rng.Uniform(-3.0, 3.0);
  const auto pushes = static_cast<Index>(1 + rng.Below(2 * trace.capacity + 5));
  const MatrixXf states = Gaussian(d, pushes, offset, 1.0, rng);
  const MatrixXf grads = Gaussian(d_a, pushes, 0.0, 1.0, rng);
  for (Index j = 0; j < pushes;) {  // in batches of random sizes
    const Index n = std::min<Index>(pushes - j, static_cast<Index>(1 + rng.Below(20)));
    inst.memory.Insert(states.middleCols(j, n), grads.middleCols(j, n));
    j += n;
  }
  const auto batch = static_cast<Index>(1 + rng.Below(24));
  inst.queries = Gaussian(d, batch, offset, 1.0, rng);
  for (Index b = 0; b < batch; b += 3) {  // every third query: a stored key plus 1e-3 noise
    const auto slot = static_cast<Index>(rng.Below(inst.memory.size()));
    for (Index j = 0; j < d; ++j)
      inst.queries(j, b) = inst.memory.keys()(slot, j) + static_cast<float>(1e-3 * rng.Normal());
  }
  return inst;
}

RetrievalOptions RandomOptions(
    SimilarityKernel kernel, Weighting weighting, int k_rule, Index d, Rng& rng) {
  RetrievalOptions o;
  o.similarity.kernel = kernel;
  o.similarity.alpha = rng.Uniform01();
  o.weighting = weighting;
  o.temperature = rng.Uniform(0.05, 2.0);
  if (kernel == SimilarityKernel::kAttention) {
    const auto d_p = static_cast<Index>(1 + rng.Below(6));
    o.similarity.w_query = Gaussian(d_p, d, 0.0, 0.5, rng).cast<double>();
    o.similarity.w_key = Gaussian(d_p, d, 0.0, 0.5, rng).cast<double>();
  }
  if (k_rule == 1) o.k = 1 + rng.Below(40);  // fixed top-k, sometimes more than m
  if (k_rule == 2) {                         // adaptive k of eq. 20
    o.k_max = 1 + rng.Below(30);
    o.k_min = rng.Below(o.k_max + 1);
  }
  return o;
}

constexpr SimilarityKernel kKernels[] = {
    SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
    SimilarityKernel::kInverseDistance, SimilarityKernel::kAttention};
constexpr Weighting kWeightings[] = {Weighting::kSoftmax, Weighting::kMedianSoftmax,
                                     Weighting::kExpDistance, Weighting::kInverseDistance};

TEST(MnemoRetrieval, MatchesReferenceForEveryKernelWeightingAndKRule) {
  Rng rng(20240611);
  Tally tally;
  for (SimilarityKernel kernel : kKernels)
    for (Weighting weighting : kWeightings)
      for (int k_rule = 0; k_rule < 3; ++k_rule)
        for (int rep = 0; rep < 3; ++rep) {
          const Eviction eviction = rep % 2 == 0 ? Eviction::kFifo : Eviction::kReservoir;
          Instance inst = RandomInstance(rng, eviction);
          const RetrievalOptions o =
              RandomOptions(kernel, weighting, k_rule, inst.memory.state_dim(), rng);
          CheckAgainstReference(inst.memory, inst.queries, o, tally,
                                std::string(ToString(kernel)) + "/" + ToString(weighting) +
                                    "/k_rule " + std::to_string(k_rule));
        }
  // The strict branch must actually have run.
  EXPECT_GT(tally.separated, tally.queries / 4) << tally.separated << " of " << tally.queries;
}

// Scores constructed with gaps: keys at distances 1, 2, ..., m from the query along random
// directions, so every kernel that decreases with distance ranks them by distance.
TEST(MnemoRetrieval, SeparatedScoresGiveIdenticalIndices) {
  Rng rng(7);
  for (SimilarityKernel kernel :
       {SimilarityKernel::kEuclidean, SimilarityKernel::kInverseDistance}) {
    const Index d = 11, m = 300;
    GradientMemory memory(d, 3, {.capacity = 256, .eviction = Eviction::kFifo, .seed = 0});
    MatrixXf q = Gaussian(d, 1, 1.0, 1.0, rng);
    MatrixXf states(d, m);
    for (Index i = 0; i < m; ++i) {
      VectorXd dir = Gaussian(d, 1, 0.0, 1.0, rng).cast<double>();
      dir.normalize();
      const double r = 0.05 * static_cast<double>((i * 37) % m + 1);  // a permutation of radii
      states.col(i) = (q.col(0).cast<double>() + r * dir).cast<float>();
    }
    memory.Insert(states, Gaussian(3, m, 0.0, 1.0, rng));
    RetrievalOptions o;
    o.similarity.kernel = kernel;
    o.k = 16;
    Tally tally;
    CheckAgainstReference(memory, q, o, tally, ToString(kernel));
    EXPECT_EQ(tally.separated, 1);
  }
}

// States far from the origin: ‖q‖² + ‖k‖² − 2 qᵀk loses most of its digits in float (with offset
// 300 its error bound exceeds the spread of the distances), so phase 1 keeps many candidates —
// and the result must still be the reference's.
TEST(MnemoRetrieval, LargeOffsetStatesStillMatchTheReference) {
  Rng rng(9);
  for (SimilarityKernel kernel : {SimilarityKernel::kEuclidean, SimilarityKernel::kMixed,
                                  SimilarityKernel::kInverseDistance}) {
    const Index d = 11;
    GradientMemory memory(d, 3, {.capacity = 400, .eviction = Eviction::kFifo, .seed = 0});
    memory.Insert(Gaussian(d, 400, 300.0, 1.0, rng), Gaussian(3, 400, 0.0, 1.0, rng));
    RetrievalOptions o;
    o.similarity.kernel = kernel;
    o.k = 8;
    Tally tally;
    CheckAgainstReference(memory, Gaussian(d, 16, 300.0, 1.0, rng), o, tally, ToString(kernel));
    RetrievalWorkspace ws;
    BatchRetrieval out;
    RetrieveBatch(memory, Gaussian(d, 16, 300.0, 1.0, rng), o, ws, out);
    EXPECT_GT(out.candidates.maxCoeff(), 8);  // the filter widened, as the bound says it must
  }
}

TEST(MnemoRetrieval, EmptyMemoryGivesZeroAndTheGateOneHalf) {
  GradientMemory memory(4, 2, {});
  RetrievalWorkspace ws;
  BatchRetrieval out;
  Rng rng(1);
  const MatrixXf q = Gaussian(4, 5, 0.0, 1.0, rng);
  RetrieveBatch(memory, q, {}, ws, out);
  EXPECT_TRUE(out.empty);
  EXPECT_TRUE(out.grad_hist.isZero(0.0f));
  EXPECT_TRUE((out.count.array() == 0).all());
  EXPECT_TRUE(out.nearest_distance.isZero(0.0f));
  // β with ∇_hist = 0: σ(0) = 1/2 (eq. 10), as the reference gives for the empty trace.
  const MatrixXf grad = Gaussian(2, 5, 0.0, 1.0, rng);
  Eigen::VectorXf beta(5);
  AdaptiveGateBatch(out.grad_hist, grad, 3.0, 1e-8, beta);
  for (Index b = 0; b < 5; ++b) {
    EXPECT_EQ(beta(b), 0.5f);
    EXPECT_EQ(AdaptiveGate(VectorXd::Zero(2), grad.col(b).cast<double>(), 3.0, 1e-8), 0.5);
  }
  // Capacity 0 behaves the same.
  GradientMemory none(4, 2, {.capacity = 0, .eviction = Eviction::kFifo, .seed = 0});
  none.Insert(q, Gaussian(2, 5, 0.0, 1.0, rng));
  RetrieveBatch(none, q, {}, ws, out);
  EXPECT_TRUE(out.empty);
  EXPECT_TRUE(out.grad_hist.isZero(0.0f));
}

TEST(MnemoRetrieval, OneItemIsEveryQuerysWholeHistory) {
  GradientMemory memory(3, 2, {});
  MatrixXf s(3, 1), g(2, 1);
  s << 1, 2, 3;
  g << 0.5, -1.5;
  memory.Insert(s, g);
  Rng rng(2);
  const MatrixXf q = Gaussian(3, 7, 0.0, 2.0, rng);
  for (SimilarityKernel kernel : kKernels) {
    RetrievalOptions o;
    o.similarity.kernel = kernel;
    o.k = 5;  // k > m
    if (kernel == SimilarityKernel::kAttention) {
      o.similarity.w_query = MatrixXd::Identity(3, 3);
      o.similarity.w_key = MatrixXd::Identity(3, 3);
    }
    RetrievalWorkspace ws;
    BatchRetrieval out;
    RetrieveBatch(memory, q, o, ws, out, RetrievalDetail::kNeighbours);
    for (Index b = 0; b < 7; ++b) {
      EXPECT_EQ(out.count(b), 1);
      EXPECT_EQ(out.indices(0, b), 0);
      EXPECT_EQ(out.weights(0, b), 1.0);  // one neighbour: weight exactly 1
      EXPECT_EQ(out.grad_hist(0, b), 0.5f);
      EXPECT_EQ(out.grad_hist(1, b), -1.5f);
      EXPECT_NEAR(out.nearest_distance(b), (q.col(b) - s.col(0)).norm(), 1e-5);
    }
  }
}

TEST(MnemoRetrieval, KLargerThanTheMemoryRetrievesEverything) {
  Rng rng(3);
  GradientMemory memory(5, 2, {});
  memory.Insert(Gaussian(5, 9, 0.0, 1.0, rng), Gaussian(2, 9, 0.0, 1.0, rng));
  RetrievalOptions o;
  o.k = 50;
  Tally tally;
  CheckAgainstReference(memory, Gaussian(5, 4, 0.0, 1.0, rng), o, tally, "k = 50, m = 9");
  RetrievalWorkspace ws;
  BatchRetrieval out;
  RetrieveBatch(memory, Gaussian(5, 4, 0.0, 1.0, rng), o, ws, out);
  EXPECT_TRUE((out.count.array() == 9).all());
}

// Exact ties (duplicate keys) go to the OLDER item, whatever slot the ring put it in.
TEST(MnemoRetrieval, DuplicateKeysTieToTheOlderItem) {
  Rng rng(4);
  const Index d = 4;
  GradientMemory memory(d, 1, {.capacity = 6, .eviction = Eviction::kFifo, .seed = 0});
  const MatrixXf dup = Gaussian(d, 1, 0.5, 1.0, rng);
  // 8 pushes into capacity 6: pushes 2..7 survive; the duplicates are pushes 3 (logical 1,
  // slot 3) and 6 (logical 4, slot 0 after the wrap).
  MatrixXf states = Gaussian(d, 8, 0.5, 3.0, rng);
  states.col(3) = dup;
  states.col(6) = dup;
  MatrixXf grads(1, 8);
  for (Index j = 0; j < 8; ++j) grads(0, j) = static_cast<float>(j);
  memory.Insert(states, grads);
  ASSERT_EQ(memory.Slot(4), 0u);
  ASSERT_EQ(memory.Slot(1), 3u);
  for (SimilarityKernel kernel :
       {SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
        SimilarityKernel::kInverseDistance}) {
    RetrievalOptions o;
    o.similarity.kernel = kernel;
    o.k = 1;
    RetrievalWorkspace ws;
    BatchRetrieval out;
    RetrieveBatch(memory, dup, o, ws, out, RetrievalDetail::kNeighbours);
    EXPECT_EQ(out.indices(0, 0), 1) << ToString(kernel);
    EXPECT_EQ(out.grad_hist(0, 0), 3.0f) << ToString(kernel);  // push 3's gradient
    o.k = 2;
    Tally tally;
    CheckAgainstReference(memory, dup, o, tally, ToString(kernel));
    RetrieveBatch(memory, dup, o, ws, out, RetrievalDetail::kNeighbours);
    EXPECT_EQ(out.indices(0, 0), 1);
    EXPECT_EQ(out.indices(1, 0), 4);
    EXPECT_EQ(out.scores(0, 0), out.scores(1, 0));
  }
}

TEST(MnemoRetrieval, ZeroNormQueryForCosineScoresZeroEverywhere) {
  Rng rng(5);
  GradientMemory memory(3, 2, {});
  memory.Insert(Gaussian(3, 12, 0.0, 1.0, rng), Gaussian(2, 12, 0.0, 1.0, rng));
  memory.Insert(MatrixXf::Zero(3, 1), Gaussian(2, 1, 0.0, 1.0, rng));  // a zero key too
  const MatrixXf q = MatrixXf::Zero(3, 2);
  for (std::size_t k : {std::size_t{0}, std::size_t{4}}) {
    RetrievalOptions o;
    o.similarity.kernel = SimilarityKernel::kCosine;
    o.k = k;
    RetrievalWorkspace ws;
    BatchRetrieval out;
    RetrieveBatch(memory, q, o, ws, out, RetrievalDetail::kNeighbours);
    for (Index b = 0; b < 2; ++b)
      for (Index j = 0; j < out.count(b); ++j) {
        EXPECT_EQ(out.scores(j, b), 0.0);  // 0 / (0 + ε)
        if (k > 0) {
          EXPECT_EQ(out.indices(j, b), j);  // all tied: the oldest first
        }
        EXPECT_NEAR(out.weights(j, b), 1.0 / out.count(b), 1e-15);  // uniform
      }
    Tally tally;
    CheckAgainstReference(memory, q, o, tally, "zero query");
  }
}

TEST(MnemoRetrieval, BadQueriesAreRefusedNamingTheField) {
  GradientMemory memory(3, 1, {});
  Rng rng(6);
  memory.Insert(Gaussian(3, 4, 0.0, 1.0, rng), Gaussian(1, 4, 0.0, 1.0, rng));
  RetrievalWorkspace ws;
  BatchRetrieval out;
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, MatrixXf::Zero(2, 3), {}, ws, out); },
                              "queries rows");
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, MatrixXf::Zero(3, 0), {}, ws, out); },
                              "queries cols");
  MatrixXf bad = MatrixXf::Zero(3, 2);
  bad(1, 1) = std::numeric_limits<float>::quiet_NaN();
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, bad, {}, ws, out); }, "queries");
  bad(1, 1) = 3e18f;  // ‖q‖² = 9e36 > kMaxSquaredNorm
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, bad, {}, ws, out); }, "queries");
  RetrievalOptions o;
  o.temperature = 0.0;
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, MatrixXf::Zero(3, 1), o, ws, out); },
                              "temperature");
  o = {};
  o.similarity.kernel = SimilarityKernel::kAttention;
  o.similarity.w_query = MatrixXd::Identity(2, 2);
  o.similarity.w_key = MatrixXd::Identity(2, 2);
  testing::ExpectThrowsNaming([&] { RetrieveBatch(memory, MatrixXf::Zero(3, 1), o, ws, out); },
                              "queries rows (W_q cols)");
}

// After a first call, the workspace and the outputs keep their buffers (no reallocation).
TEST(MnemoRetrieval, BuffersAreReusedAfterTheFirstCall) {
  Rng rng(8);
  GradientMemory memory(11, 3, {.capacity = 500, .eviction = Eviction::kFifo, .seed = 0});
  RetrievalOptions o;
  o.k = 16;
  o.weighting = Weighting::kMedianSoftmax;
  RetrievalWorkspace ws;
  BatchRetrieval out;
  const MatrixXf q = Gaussian(11, 64, 0.0, 1.0, rng);
  memory.Insert(Gaussian(11, 100, 0.0, 1.0, rng), Gaussian(3, 100, 0.0, 1.0, rng));
  RetrieveBatch(memory, q, o, ws, out);
  const std::vector<const void*> before = {
      ws.scores.data(),     ws.lo.data(),        ws.hi.data(),
      ws.candidates.data(), ws.chunk_max.data(), ws.weights.data(),
      out.grad_hist.data(), ws.gemm.block_a(),   ws.gemm.block_b()};
  for (int step = 0; step < 5; ++step) {
    memory.Insert(Gaussian(11, 100, 0.0, 1.0, rng), Gaussian(3, 100, 0.0, 1.0, rng));
    RetrieveBatch(memory, q, o, ws, out);
  }
  const std::vector<const void*> after = {
      ws.scores.data(),     ws.lo.data(),        ws.hi.data(),
      ws.candidates.data(), ws.chunk_max.data(), ws.weights.data(),
      out.grad_hist.data(), ws.gemm.block_a(),   ws.gemm.block_b()};
  EXPECT_EQ(before, after);
}

}  // namespace
}  // namespace mnemo::batched
