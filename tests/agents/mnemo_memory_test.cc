// The float32 gradient memory (agents/mnemo/gradient_memory.h) against reference/evolution_trace.h:
// the same pushes give the same items in the same logical order, under FIFO and reservoir, for
// batches of any size.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "agents/mnemo/gradient_memory.h"
#include "core/rng.h"
#include "reference/evolution_trace.h"
#include "tests/support/testing.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;
using Eigen::MatrixXf;
using Eigen::VectorXd;

MatrixXf Gaussian(Index rows, Index cols, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
  return x;
}

// Pushes the same random pairs into both, in random batch sizes, and compares after every batch.
void CheckSameAsReference(Eviction eviction, std::uint64_t seed) {
  Rng rng(seed);
  for (int rep = 0; rep < 20; ++rep) {
    EvolutionTraceOptions options;
    options.capacity = rng.Below(40);
    options.eviction = eviction;
    options.seed = rng.Next();
    const auto d = static_cast<Index>(1 + rng.Below(6));
    const auto d_a = static_cast<Index>(1 + rng.Below(3));
    GradientMemory memory(d, d_a, options);
    EvolutionTrace<VectorXd> trace(options);
    for (int batch = 0; batch < 12; ++batch) {
      const auto n = static_cast<Index>(rng.Below(15));  // 0 pairs is allowed
      const MatrixXf s = Gaussian(d, n, rng);
      const MatrixXf g = Gaussian(d_a, n, rng);
      memory.Insert(s, g);
      for (Index j = 0; j < n; ++j) trace.Push(s.col(j).cast<double>(), g.col(j).cast<double>());
      ASSERT_EQ(memory.size(), trace.size());
      ASSERT_EQ(memory.pushes(), trace.pushes());
      ASSERT_EQ(memory.rng(), Rng(memory.rng()));  // (copyable state, for checkpoints)
      for (std::size_t i = 0; i < trace.size(); ++i) {
        const auto slot = static_cast<Index>(memory.Slot(i));
        ASSERT_EQ(memory.Logical(memory.Slot(i)), i);
        // Exactly equal: both store the same float values (the trace as doubles).
        ASSERT_EQ(VectorXd(memory.keys().row(slot).transpose().cast<double>()), trace.state(i))
            << "item " << i;
        ASSERT_EQ(VectorXd(memory.values().row(slot).transpose().cast<double>()), trace.signal(i))
            << "item " << i;
        const double sq = trace.state(i).squaredNorm();
        EXPECT_NEAR(memory.key_squared_norms()[slot], sq, 1e-6 * std::max(1.0, sq));
        EXPECT_NEAR(memory.key_norms()[slot], std::sqrt(sq), 1e-6 * std::max(1.0, std::sqrt(sq)));
      }
    }
    memory.Clear();
    trace.Clear();
    EXPECT_EQ(memory.size(), 0u);
    EXPECT_EQ(memory.rng(), Rng(options.seed));  // reseeded, as the reference
  }
}

TEST(MnemoMemory, FifoKeepsTheReferenceTracesItems) {
  CheckSameAsReference(Eviction::kFifo, 11);
}

TEST(MnemoMemory, ReservoirKeepsTheReferenceTracesItems) {
  CheckSameAsReference(Eviction::kReservoir, 12);
}

TEST(MnemoMemory, FifoOrderIsOldestFirstAfterTheWrap) {
  GradientMemory memory(1, 1, {.capacity = 4, .eviction = Eviction::kFifo, .seed = 0});
  MatrixXf s(1, 6), g(1, 6);
  for (Index j = 0; j < 6; ++j) s(0, j) = g(0, j) = static_cast<float>(j);
  memory.Insert(s, g);  // pushes 0..5 into 4 slots: 2, 3, 4, 5 survive
  ASSERT_EQ(memory.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_EQ(memory.keys()(static_cast<Index>(memory.Slot(i)), 0), static_cast<float>(i + 2));
}

TEST(MnemoMemory, CapacityZeroKeepsNothingButCounts) {
  GradientMemory memory(2, 1, {.capacity = 0, .eviction = Eviction::kReservoir, .seed = 0});
  Rng rng(1);
  memory.Insert(Gaussian(2, 5, rng), Gaussian(1, 5, rng));
  EXPECT_EQ(memory.size(), 0u);
  EXPECT_EQ(memory.pushes(), 5u);
}

TEST(MnemoMemory, StorageIsAllocatedOnceAtTheCapacity) {
  GradientMemory memory(11, 3, {.capacity = 1000, .eviction = Eviction::kFifo, .seed = 0});
  EXPECT_EQ(memory.keys().rows(), 1000);
  EXPECT_EQ(memory.keys().cols(), 11);
  EXPECT_EQ(memory.values().rows(), 1000);
  const float* keys = memory.keys().data();
  Rng rng(2);
  for (int i = 0; i < 30; ++i) memory.Insert(Gaussian(11, 100, rng), Gaussian(3, 100, rng));
  EXPECT_EQ(memory.keys().data(), keys);
  EXPECT_EQ(memory.size(), 1000u);
}

TEST(MnemoMemory, BadPairsAreRefusedNamingTheFieldAndNothingIsStored) {
  GradientMemory memory(3, 2, {});
  testing::ExpectThrowsNaming([&] { memory.Insert(MatrixXf::Zero(2, 1), MatrixXf::Zero(2, 1)); },
                              "states rows");
  testing::ExpectThrowsNaming([&] { memory.Insert(MatrixXf::Zero(3, 1), MatrixXf::Zero(1, 1)); },
                              "gradients rows");
  testing::ExpectThrowsNaming([&] { memory.Insert(MatrixXf::Zero(3, 2), MatrixXf::Zero(2, 1)); },
                              "gradients cols");
  MatrixXf s = MatrixXf::Zero(3, 2);
  s(2, 1) = std::numeric_limits<float>::infinity();
  testing::ExpectThrowsNaming([&] { memory.Insert(s, MatrixXf::Zero(2, 2)); }, "states", "inf");
  MatrixXf g = MatrixXf::Zero(2, 2);
  g(0, 0) = 2e18f;  // ‖∇‖² = 4e36 > kMaxSquaredNorm
  testing::ExpectThrowsNaming([&] { memory.Insert(MatrixXf::Zero(3, 2), g); }, "gradients");
  EXPECT_EQ(memory.size(), 0u);
  EXPECT_EQ(memory.pushes(), 0u);
  testing::ExpectThrowsNaming([] { GradientMemory(0, 2, {}); }, "state_dim");
  testing::ExpectThrowsNaming([] { GradientMemory(2, 0, {}); }, "action_dim");
}

}  // namespace
}  // namespace mnemo::batched
