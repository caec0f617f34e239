// The Mnemo-π distribution memory (agents/mnemo/distribution_memory.h): the reference trace's
// eviction and order for (state, distribution) items, the item checks, and bit-exact Save / Load.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "agents/mnemo/distribution_memory.h"
#include "core/errors.h"
#include "core/rng.h"
#include "reference/evolution_trace.h"
#include "tests/support/testing.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;
using Eigen::MatrixXf;
using Eigen::VectorXd;

MatrixXf MemoryNormal(Index rows, Index cols, Rng& rng, double scale = 1.0) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(scale * rng.Normal());
  return x;
}

MatrixXf PositiveStd(Index rows, Index cols, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = static_cast<float>(std::exp(0.5 * rng.Normal()));
  return x;
}

// Columns that are float probability vectors (a float softmax of normals).
MatrixXf MemoryProbabilities(Index n, Index cols, Rng& rng) {
  MatrixXf p(n, cols);
  for (Index b = 0; b < cols; ++b) {
    double sum = 0.0;
    for (Index i = 0; i < n; ++i) sum += (p(i, b) = static_cast<float>(std::exp(rng.Normal())));
    for (Index i = 0; i < n; ++i) p(i, b) = static_cast<float>(p(i, b) / sum);
  }
  return p;
}

// The memory against reference/evolution_trace.h fed the same items ([μ, σ] or p as the signal).
void CheckSameAsReference(PolicyKind kind, Eviction eviction, std::uint64_t seed) {
  Rng rng(seed);
  for (int rep = 0; rep < 12; ++rep) {
    EvolutionTraceOptions options;
    options.capacity = rng.Below(30);
    options.eviction = eviction;
    options.seed = rng.Next();
    const auto d = static_cast<Index>(1 + rng.Below(6));
    const auto d_a = static_cast<Index>(1 + rng.Below(4));
    DistributionMemory memory(kind, d, d_a, options);
    EvolutionTrace<VectorXd> trace(options);
    for (int batch = 0; batch < 10; ++batch) {
      const auto n = static_cast<Index>(rng.Below(12));
      const MatrixXf s = MemoryNormal(d, n, rng);
      if (kind == PolicyKind::kDiagGaussian) {
        const MatrixXf mu = MemoryNormal(d_a, n, rng), sigma = PositiveStd(d_a, n, rng);
        memory.Insert(s, mu, sigma);
        for (Index j = 0; j < n; ++j) {
          VectorXd signal(2 * d_a);
          signal << mu.col(j).cast<double>(), sigma.col(j).cast<double>();
          trace.Push(s.col(j).cast<double>(), signal);
        }
      } else {
        const MatrixXf p = MemoryProbabilities(d_a, n, rng);
        memory.Insert(s, p);
        for (Index j = 0; j < n; ++j) trace.Push(s.col(j).cast<double>(), p.col(j).cast<double>());
      }
      ASSERT_EQ(memory.size(), trace.size());
      ASSERT_EQ(memory.pushes(), trace.pushes());
      for (std::size_t i = 0; i < trace.size(); ++i) {
        ASSERT_EQ(VectorXd(memory.State(i).cast<double>()), trace.state(i)) << "item " << i;
        if (kind == PolicyKind::kDiagGaussian) {
          ASSERT_EQ(VectorXd(memory.Mean(i).cast<double>()), trace.signal(i).head(d_a));
          ASSERT_EQ(VectorXd(memory.Std(i).cast<double>()), trace.signal(i).tail(d_a));
        } else {
          ASSERT_EQ(VectorXd(memory.Probs(i).cast<double>()), trace.signal(i));
        }
      }
    }
  }
}

TEST(MnemoPiMemory, FifoKeepsTheReferenceTracesItemsInOrder) {
  CheckSameAsReference(PolicyKind::kDiagGaussian, Eviction::kFifo, 11);
  CheckSameAsReference(PolicyKind::kCategorical, Eviction::kFifo, 12);
}

TEST(MnemoPiMemory, ReservoirKeepsTheReferenceTracesItems) {
  CheckSameAsReference(PolicyKind::kDiagGaussian, Eviction::kReservoir, 13);
  CheckSameAsReference(PolicyKind::kCategorical, Eviction::kReservoir, 14);
}

TEST(MnemoPiMemory, BadItemsAreRefusedNamingTheFieldAndNothingIsStored) {
  Rng rng(3);
  DistributionMemory g(PolicyKind::kDiagGaussian, 3, 2, {.capacity = 8});
  DistributionMemory c(PolicyKind::kCategorical, 3, 4, {.capacity = 8});
  const MatrixXf s = MemoryNormal(3, 2, rng);
  MatrixXf mu = MemoryNormal(2, 2, rng), sigma = PositiveStd(2, 2, rng);
  MatrixXf p = MemoryProbabilities(4, 2, rng);
  MatrixXf bad_sigma = sigma;
  bad_sigma(1, 1) = 0.0f;
  testing::ExpectThrowsNaming([&] { g.Insert(s, mu, bad_sigma); }, "stds", "column 1 row 1");
  bad_sigma(1, 1) = -2.0f;
  testing::ExpectThrowsNaming([&] { g.Insert(s, mu, bad_sigma); }, "stds", "-2");
  MatrixXf bad_mu = mu;
  bad_mu(0, 0) = std::numeric_limits<float>::quiet_NaN();
  testing::ExpectThrowsNaming([&] { g.Insert(s, bad_mu, sigma); }, "means");
  testing::ExpectThrowsNaming([&] { g.Insert(s, mu.topRows(1), sigma); }, "means rows");
  testing::ExpectThrowsNaming([&] { g.Insert(s, p); }, "kind");
  MatrixXf bad_p = p;
  bad_p(0, 1) += 0.01f;  // sums to 1.01
  testing::ExpectThrowsNaming([&] { c.Insert(s, bad_p); }, "probs", "sum");
  bad_p = p;
  bad_p(2, 0) = -1e-3f;
  testing::ExpectThrowsNaming([&] { c.Insert(s, bad_p); }, "probs", "column 0 row 2");
  testing::ExpectThrowsNaming([&] { c.Insert(s, mu, sigma); }, "kind");
  testing::ExpectThrowsNaming([&] { c.Insert(s.topRows(2), p); }, "states rows");
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(c.size(), 0u);
  EXPECT_EQ(g.pushes(), 0u);
  testing::ExpectThrowsNaming([] { DistributionMemory(PolicyKind::kCategorical, 3, 0); },
                              "action_dim");
  EXPECT_EQ(ParsePolicyKind(ToString(PolicyKind::kCategorical)), PolicyKind::kCategorical);
  EXPECT_EQ(ParsePolicyKind(ToString(PolicyKind::kDiagGaussian)), PolicyKind::kDiagGaussian);
  testing::ExpectThrowsNaming([] { ParsePolicyKind("beta"); }, "dist_type", "beta");
}

// Save, Load into a fresh memory: the same bytes, and the same future (reservoir draws included).
TEST(MnemoPiMemory, SaveLoadIsBitExactAndContinuesIdentically) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    for (Eviction eviction : {Eviction::kFifo, Eviction::kReservoir}) {
      Rng rng(21);
      const EvolutionTraceOptions options{.capacity = 17, .eviction = eviction, .seed = 5};
      DistributionMemory a(kind, 4, 3, options), b(kind, 4, 3, options);
      const auto push = [&](DistributionMemory& m, Rng& r, Index n) {
        const MatrixXf s = MemoryNormal(4, n, r);
        if (kind == PolicyKind::kDiagGaussian) {
          const MatrixXf mu = MemoryNormal(3, n, r);
          const MatrixXf sigma = PositiveStd(3, n, r);
          m.Insert(s, mu, sigma);
        } else {
          m.Insert(s, MemoryProbabilities(3, n, r));
        }
      };
      push(a, rng, 40);  // full, wrapped (FIFO) / with reservoir draws
      std::stringstream stream;
      a.Save(stream);
      b.Load(stream);
      ASSERT_EQ(b.size(), a.size());
      ASSERT_EQ(b.pushes(), a.pushes());
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(b.State(i), a.State(i));
        EXPECT_EQ(b.items().values().row(static_cast<Index>(b.items().Slot(i))),
                  a.items().values().row(static_cast<Index>(a.items().Slot(i))));
      }
      std::stringstream again;
      b.Save(again);
      EXPECT_EQ(again.str(), stream.str());  // the saved bytes are a fixed point
      Rng r1(99), r2(99);
      push(a, r1, 25);
      push(b, r2, 25);
      std::stringstream sa, sb;
      a.Save(sa);
      b.Save(sb);
      EXPECT_EQ(sa.str(), sb.str()) << ToString(kind) << " " << static_cast<int>(eviction);
    }
  }
}

TEST(MnemoPiMemory, LoadRefusesAnotherShapeAndChangesNothing) {
  Rng rng(4);
  DistributionMemory a(PolicyKind::kDiagGaussian, 4, 3, {.capacity = 10});
  const MatrixXf s0 = MemoryNormal(4, 5, rng), mu0 = MemoryNormal(3, 5, rng),
                 sd0 = PositiveStd(3, 5, rng);
  a.Insert(s0, mu0, sd0);
  std::stringstream stream;
  a.Save(stream);
  const std::string bytes = stream.str();
  DistributionMemory other_capacity(PolicyKind::kDiagGaussian, 4, 3, {.capacity = 11});
  other_capacity.Insert(s0.leftCols(2), mu0.leftCols(2), sd0.leftCols(2));
  std::stringstream s1(bytes);
  testing::ExpectThrowsNaming([&] { other_capacity.Load(s1); }, "distribution_memory.capacity");
  EXPECT_EQ(other_capacity.size(), 2u);
  DistributionMemory categorical(PolicyKind::kCategorical, 4, 3, {.capacity = 10});
  std::stringstream s2(bytes);
  testing::ExpectThrowsNaming([&] { categorical.Load(s2); }, "distribution_memory.kind");
  std::stringstream s3(bytes.substr(0, bytes.size() / 2));  // truncated
  DistributionMemory same(PolicyKind::kDiagGaussian, 4, 3, {.capacity = 10});
  EXPECT_THROW(same.Load(s3), InvalidArgument);
  EXPECT_EQ(same.size(), 0u);
}

}  // namespace
}  // namespace mnemo::batched
