// agents/mappo/chunks: recurrent MAPPO's chunk layout (specs/mpe-mappo.md B7) — the spec's worked
// facts for Spread, the partition of the flat stream, gathering from time-major rollout arrays
// (checked against arrays whose columns spell out their own (t, e, agent)), the round trip
// gather ∘ scatter, the refusals, and the property the layout exists for: a Gru run over
// gathered chunks from the stored hidden states, with the masks, reproduces the rollout's
// step-by-step outputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "agents/mappo/chunks.h"
#include "agents/nn/gru.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"
#include "tests/support/testing.h"

namespace mnemo::agents {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

ChunkLayout ChunksSpreadLayout() {
  return MakeChunkLayout(/*num_threads=*/128, /*num_agents=*/3, /*episode_length=*/25,
                         /*data_chunk_length=*/10);
}

// A rollout array with S slots whose column (t·E + e)·N + i is (t, e, i, 1000·t + 10·e + i)ᵀ: a
// gathered column then says where it came from, independently of RolloutColumn.
Eigen::MatrixXf ChunksSelfDescribingRollout(const ChunkLayout& l, int slots) {
  Eigen::MatrixXf a(4, Eigen::Index{slots} * l.num_threads * l.num_agents);
  for (int t = 0; t < slots; ++t)
    for (int e = 0; e < l.num_threads; ++e)
      for (int i = 0; i < l.num_agents; ++i) {
        const Eigen::Index col = (Eigen::Index{t} * l.num_threads + e) * l.num_agents + i;
        a.col(col) << static_cast<float>(t), static_cast<float>(e), static_cast<float>(i),
            static_cast<float>(1000 * t + 10 * e + i);
      }
  return a;
}

TEST(MappoChunks, SpreadHas960ChunksOf10) {
  const ChunkLayout l = ChunksSpreadLayout();
  EXPECT_EQ(l.num_sequences(), 384);
  EXPECT_EQ(l.num_steps(), 9600);  // 25 × 128 × 3
  EXPECT_EQ(l.num_chunks(), 960);
}

// Flat 20–29 = steps 20–24 of sequence 0 + steps 0–4 of sequence 1; 30–39 = steps 5–14 and
// 40–49 = steps 15–24 of sequence 1.
TEST(MappoChunks, SpreadChunkTwoSpansTwoSequences) {
  const ChunkLayout l = ChunksSpreadLayout();
  EXPECT_EQ(l.FlatStart(2), 20);
  for (int s = 0; s < 10; ++s) {
    const ChunkStep step = l.StepOfChunk(2, s);
    EXPECT_EQ(step.flat, 20 + s);
    EXPECT_EQ(step.sequence, s < 5 ? 0 : 1) << s;
    EXPECT_EQ(step.time, s < 5 ? 20 + s : s - 5) << s;
    EXPECT_EQ(step.thread, 0);
    EXPECT_EQ(step.agent, step.sequence);  // sequences 0 and 1 are agents 0 and 1 of thread 0
    EXPECT_EQ(l.StepOfChunk(3, s).sequence, 1);
    EXPECT_EQ(l.StepOfChunk(3, s).time, 5 + s);
    EXPECT_EQ(l.StepOfChunk(4, s).sequence, 1);
    EXPECT_EQ(l.StepOfChunk(4, s).time, 15 + s);
  }
  // Sequence 3 = thread 1, agent 0 (q = e·N + i).
  EXPECT_EQ(l.StepOfFlat(75).thread, 1);
  EXPECT_EQ(l.StepOfFlat(75).agent, 0);
  EXPECT_EQ(l.StepOfFlat(75).time, 0);
}

// Every 50 flat steps (5 chunks) the pattern repeats two sequences later, at the same times.
TEST(MappoChunks, SpreadPatternRepeatsEveryFiftySteps) {
  const ChunkLayout l = ChunksSpreadLayout();
  for (Eigen::Index c = 0; c + 5 < l.num_chunks(); ++c)
    for (int s = 0; s < 10; ++s) {
      const ChunkStep a = l.StepOfChunk(c, s);
      const ChunkStep b = l.StepOfChunk(c + 5, s);
      ASSERT_EQ(b.sequence, a.sequence + 2) << c << "," << s;
      ASSERT_EQ(b.time, a.time) << c << "," << s;
    }
}

// The chunks partition the steps, and RolloutColumn maps them one-to-one onto the columns of a
// T-slot rollout array: every (t, e, agent) is in exactly one chunk, once.
TEST(MappoChunks, ChunksCoverEveryRolloutStepOnce) {
  for (const ChunkLayout& l : {ChunksSpreadLayout(), MakeChunkLayout(2, 3, 4, 6),
                               MakeChunkLayout(5, 1, 3, 15), MakeChunkLayout(1, 2, 7, 1)}) {
    std::vector<int> hits(static_cast<std::size_t>(l.num_steps()), 0);
    for (Eigen::Index c = 0; c < l.num_chunks(); ++c)
      for (int s = 0; s < l.data_chunk_length; ++s)
        ++hits[static_cast<std::size_t>(l.RolloutColumn(l.StepOfChunk(c, s).flat))];
    for (std::size_t col = 0; col < hits.size(); ++col) ASSERT_EQ(hits[col], 1) << col;
  }
}

TEST(MappoChunks, RolloutColumnIsTimeMajor) {
  const ChunkLayout l = MakeChunkLayout(2, 3, 4, 2);  // E = 2, N = 3, T = 4
  // (e = 1, i = 0, t = 2): flat (1·3 + 0)·4 + 2 = 14; column (2·2 + 1)·3 + 0 = 15.
  EXPECT_EQ(l.RolloutColumn(14), 15);
  // (e = 0, i = 2, t = 1): flat (0·3 + 2)·4 + 1 = 9; column (1·2 + 0)·3 + 2 = 8.
  EXPECT_EQ(l.RolloutColumn(9), 8);
}

TEST(MappoChunks, GatherPutsStepSOfChunkKAtColumnSKPlusK) {
  const ChunkLayout layout = MakeChunkLayout(3, 2, 6, 4);  // 36 steps, 9 chunks
  const int slots = 7;                                     // T + 1, as the buffers with a bootstrap
  const Eigen::MatrixXf rollout = ChunksSelfDescribingRollout(layout, slots);
  const std::vector<int> chunks = {7, 2, 2, 0, 8};
  const Eigen::Index k_count = static_cast<Eigen::Index>(chunks.size());
  Eigen::MatrixXf out(4, 4 * k_count);
  GatherChunkSteps(layout, chunks, rollout, out);
  for (Eigen::Index k = 0; k < k_count; ++k)
    for (int s = 0; s < 4; ++s) {
      // Step s of chunk c is flat 4c + s: sequence (4c + s) div 6 = e·2 + i, time (4c + s) mod 6.
      const int flat = 4 * chunks[k] + s;
      const int sequence = flat / 6;
      const Eigen::VectorXf col = out.col(s * k_count + k);
      EXPECT_EQ(col(0), static_cast<float>(flat % 6)) << k << "," << s;      // t
      EXPECT_EQ(col(1), static_cast<float>(sequence / 2)) << k << "," << s;  // e
      EXPECT_EQ(col(2), static_cast<float>(sequence % 2)) << k << "," << s;  // agent
    }
  // Initial states: the stored state of each chunk's first step.
  Eigen::MatrixXf h0(4, k_count);
  GatherChunkInitialStates(layout, chunks, rollout, h0);
  for (Eigen::Index k = 0; k < k_count; ++k) EXPECT_EQ(h0.col(k), out.col(k)) << k;
  // Masks: from a one-row array, as out(s, k).
  const Eigen::MatrixXf masks_rollout = rollout.row(3);
  Eigen::MatrixXf masks(4, k_count);
  GatherChunkMasks(layout, chunks, masks_rollout, masks);
  for (Eigen::Index k = 0; k < k_count; ++k)
    for (int s = 0; s < 4; ++s) EXPECT_EQ(masks(s, k), out(3, s * k_count + k));
}

// Spread from the second iteration on: mask 0 at every sequence's step 0. Chunk 2's masks are
// 1 except at its step 5 (sequence 1, t = 0); chunk 3's are all 1; chunk 5 starts sequence 2.
TEST(MappoChunks, SpreadMasksResetWhereASequenceBegins) {
  const ChunkLayout l = ChunksSpreadLayout();
  Eigen::MatrixXf masks_rollout = Eigen::MatrixXf::Ones(1, 26 * 384);
  masks_rollout.leftCols(384).setZero();  // slot 0 of every (thread, agent)
  const std::vector<int> chunks = {2, 3, 5};
  Eigen::MatrixXf masks(10, 3);
  GatherChunkMasks(l, chunks, masks_rollout, masks);
  for (int s = 0; s < 10; ++s) {
    EXPECT_EQ(masks(s, 0), s == 5 ? 0.0f : 1.0f) << s;
    EXPECT_EQ(masks(s, 1), 1.0f) << s;
    EXPECT_EQ(masks(s, 2), s == 0 ? 0.0f : 1.0f) << s;
  }
}

TEST(MappoChunks, ScatterUndoesGather) {
  const ChunkLayout layout = MakeChunkLayout(4, 3, 5, 6);  // 60 steps, 10 chunks
  Rng rng(31);
  Eigen::MatrixXf rollout(3, 6 * 12);  // S = T + 1 = 6 slots
  for (Eigen::Index i = 0; i < rollout.size(); ++i)
    rollout.data()[i] = static_cast<float>(rng.Normal());
  // A random permutation of all chunks (Fisher–Yates with the project's Rng).
  std::vector<int> order(static_cast<std::size_t>(layout.num_chunks()));
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t i = order.size() - 1; i > 0; --i)
    std::swap(order[i], order[static_cast<std::size_t>(rng.Below(i + 1))]);
  Eigen::MatrixXf gathered(3, 6 * 10);
  GatherChunkSteps(layout, order, rollout, gathered);
  Eigen::MatrixXf back = Eigen::MatrixXf::Constant(3, 6 * 12, -7.0f);
  ScatterChunkSteps(layout, order, gathered, back);
  // Slots 0 … T − 1 come back; the bootstrap slot T is not part of any chunk.
  EXPECT_EQ(back.leftCols(5 * 12), rollout.leftCols(5 * 12));
  EXPECT_EQ(back.rightCols(12), Eigen::MatrixXf::Constant(3, 12, -7.0f));
  // And gather ∘ scatter is the identity on chunk-major data.
  Eigen::MatrixXf again(3, 6 * 10);
  GatherChunkSteps(layout, order, back, again);
  EXPECT_EQ(again, gathered);
}

TEST(MappoChunks, RefusesBadLayoutsAndArrays) {
  // 1 thread × 1 agent × 25 steps is not a multiple of 10.
  ExpectThrowsNaming([] { MakeChunkLayout(1, 1, 25, 10); }, "chunks.data_chunk_length", "got 10");
  ExpectThrowsNaming([] { MakeChunkLayout(0, 3, 25, 10); }, "chunks.num_threads", "got 0");
  ExpectThrowsNaming([] { MakeChunkLayout(2, -1, 25, 10); }, "chunks.num_agents", "got -1");
  ExpectThrowsNaming([] { MakeChunkLayout(2, 1, 0, 10); }, "chunks.episode_length", "got 0");
  ExpectThrowsNaming([] { MakeChunkLayout(2, 1, 5, 0); }, "chunks.data_chunk_length", "got 0");
  const ChunkLayout l = MakeChunkLayout(2, 1, 5, 5);  // 2 chunks
  const Eigen::MatrixXf rollout = Eigen::MatrixXf::Zero(2, 10);
  Eigen::MatrixXf out(2, 5);
  const std::vector<int> bad_chunk = {2};
  ExpectThrowsNaming([&] { GatherChunkSteps(l, bad_chunk, rollout, out); }, "chunks[0]", "got 2");
  const std::vector<int> one = {1};
  const Eigen::MatrixXf short_rollout = Eigen::MatrixXf::Zero(2, 8);  // 4 slots of E·N = 2 < T
  ExpectThrowsNaming([&] { GatherChunkSteps(l, one, short_rollout, out); }, "rollout", "got 8");
  Eigen::MatrixXf wrong_out(2, 4);
  ExpectThrowsNaming([&] { GatherChunkSteps(l, one, rollout, wrong_out); }, "out", "got 2×4");
  Eigen::MatrixXf masks(5, 1);
  ExpectThrowsNaming([&] { GatherChunkMasks(l, one, rollout, masks); }, "rollout_masks", "got 2");
}

TEST(MappoChunks, ShuffleGivesAFreshPermutationPerEpoch) {
  const ChunkLayout l = ChunksSpreadLayout();
  EXPECT_EQ(ChunkMiniBatchSize(l, 1), 960);  // Spread: num_mini_batch = 1
  EXPECT_EQ(ChunkMiniBatchSize(l, 7), 137);  // 960 div 7; the last 960 mod 7 = 1 unused
  Rng rng(5);
  std::vector<int> order, again;
  ShuffleChunks(l, 1, rng, order);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> all(960);
  std::iota(all.begin(), all.end(), 0);
  EXPECT_EQ(sorted, all);
  EXPECT_NE(order, all);
  ShuffleChunks(l, 1, rng, again);  // the next epoch: another permutation
  EXPECT_NE(again, order);
  Rng same(5);
  ShuffleChunks(l, 1, same, again);  // same seed, same permutation
  EXPECT_EQ(again, order);
  if (mnemo::testing::kAllocationCountingAvailable) {
    EXPECT_EQ(mnemo::testing::CountAllocations([&] { ShuffleChunks(l, 1, rng, order); }), 0);
  }
  ExpectThrowsNaming([&] { ShuffleChunks(l, 0, rng, order); }, "num_mini_batch", "got 0");
  ExpectThrowsNaming([&] { ChunkMiniBatchSize(l, 961); }, "num_mini_batch", "got 961");
}

// Uniform: each of the 3! orders of 3 chunks comes up with probability 1/6. 6,000 draws: each
// count is 1,000 ± 29 (one standard deviation √(6000 · 1/6 · 5/6)); the bound is 6 of them.
TEST(MappoChunks, ShuffleIsUniformOverPermutations) {
  const ChunkLayout l = MakeChunkLayout(3, 1, 2, 2);  // 3 chunks
  Rng rng(17);
  std::map<std::vector<int>, int> counts;
  std::vector<int> order;
  for (int i = 0; i < 6000; ++i) {
    ShuffleChunks(l, 1, rng, order);
    ++counts[order];
  }
  EXPECT_EQ(counts.size(), 6u);
  for (const auto& [perm, n] : counts) EXPECT_NEAR(n, 1000, 175) << perm[0] << perm[1] << perm[2];
}

// The reason for the layout (B7): a rollout runs the Gru one step at a time for all E·N
// sequences, storing the hidden state before each step; a training pass over chunks, each from
// its stored first state, with the gathered masks (0 where an episode begins, here at every
// sequence's step 0, as from the second iteration on), gives the same outputs — also for the
// chunks that span two sequences.
TEST(MappoChunks, GruOverChunksReproducesTheRollout) {
  const ChunkLayout layout = MakeChunkLayout(2, 2, 5, 4);  // 4 sequences of 5, 5 chunks of 4
  const int in = 3, hidden = 4;
  const Eigen::Index per_slot = layout.num_sequences();
  const Eigen::Index columns = 5 * per_slot;
  Rng rng(41);
  nn::Gru gru({in, hidden});
  nn::InitGruOrthogonal(gru, rng);
  for (Eigen::Index i = 0; i < gru.bias_hh().size(); ++i)  // non-zero biases, so b_hn matters
    gru.bias_hh()(i) = static_cast<float>(0.3 * rng.Normal());
  Eigen::MatrixXf obs(in, columns);
  for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
  Eigen::MatrixXf masks_rollout = Eigen::MatrixXf::Ones(1, columns);
  masks_rollout.leftCols(per_slot).setZero();
  // The rollout: slot t of every array is columns [t·E·N, (t+1)·E·N).
  Eigen::MatrixXf hidden_rollout(hidden, columns), out_rollout(hidden, columns);
  Eigen::MatrixXf h(hidden, per_slot);
  for (Eigen::Index i = 0; i < h.size(); ++i)  // the last iteration's state, killed by mask 0
    h.data()[i] = static_cast<float>(rng.Normal());
  for (int t = 0; t < 5; ++t) {
    hidden_rollout.middleCols(t * per_slot, per_slot) = h;
    const Eigen::MatrixXf x = obs.middleCols(t * per_slot, per_slot);
    const Eigen::MatrixXf m = masks_rollout.middleCols(t * per_slot, per_slot);
    out_rollout.middleCols(t * per_slot, per_slot) = gru.Forward(x, h, m);
    h = gru.final_state();
  }
  const std::vector<int> chunks = {3, 0, 4, 1, 2};
  const Eigen::Index k_count = 5;
  Eigen::MatrixXf x(in, 4 * k_count), h0(hidden, k_count), masks(4, k_count);
  GatherChunkSteps(layout, chunks, obs, x);
  GatherChunkInitialStates(layout, chunks, hidden_rollout, h0);
  GatherChunkMasks(layout, chunks, masks_rollout, masks);
  const Eigen::MatrixXf out = gru.Forward(x, h0, masks);
  Eigen::MatrixXf expected(hidden, 4 * k_count);
  GatherChunkSteps(layout, chunks, out_rollout, expected);
  EXPECT_LT((out - expected).cwiseAbs().maxCoeff(), 1e-6f);
  // Without the masks the chunks that span two sequences (chunk 1 = flat 4–7, steps 4 | 0–2)
  // carry the state across: the masks are what make the layout correct.
  const Eigen::MatrixXf unmasked = gru.Forward(x, h0, Eigen::MatrixXf::Ones(4, k_count));
  EXPECT_GT((unmasked - expected).cwiseAbs().maxCoeff(), 1e-3f);
}

}  // namespace
}  // namespace mnemo::agents
