#include "agents/mappo/chunks.h"

#include <string>
#include <utility>

#include "core/errors.h"

namespace mnemo::agents {
namespace {

using Index = Eigen::Index;

void RequireAtLeastOne(int value, std::string_view field, const char* member) {
  if (value < 1)
    ThrowInvalid(std::string(field) + "." + member,
                 "must be >= 1 (got " + std::to_string(value) + ")");
}

// The rollout array has a whole number S >= T of time slots of E·N columns each.
void RequireRolloutColumns(const ChunkLayout& layout, Index cols, std::string_view field) {
  const Index per_slot = layout.num_sequences();
  if (cols % per_slot != 0 || cols / per_slot < layout.episode_length)
    ThrowInvalid(
        field,
        "needs S·E·N columns with S >= episode_length = " + std::to_string(layout.episode_length) +
            " slots of E·N = " + std::to_string(per_slot) + " (got " + std::to_string(cols) + ")");
}

void RequireChunks(const ChunkLayout& layout, std::span<const int> chunks) {
  const Index count = layout.num_chunks();
  for (std::size_t k = 0; k < chunks.size(); ++k)
    if (chunks[k] < 0 || chunks[k] >= count)
      ThrowInvalid(
          "chunks[" + std::to_string(k) + "]",
          "must be in [0, " + std::to_string(count) + ") (got " + std::to_string(chunks[k]) + ")");
}

void RequireShape(
    Index rows, Index cols, Index want_rows, Index want_cols, std::string_view field) {
  if (rows != want_rows || cols != want_cols)
    ThrowInvalid(field, "must be " + std::to_string(want_rows) + "×" + std::to_string(want_cols) +
                            " (got " + std::to_string(rows) + "×" + std::to_string(cols) + ")");
}

}  // namespace

void ChunkLayout::Validate(std::string_view field) const {
  RequireAtLeastOne(num_threads, field, "num_threads");
  RequireAtLeastOne(num_agents, field, "num_agents");
  RequireAtLeastOne(episode_length, field, "episode_length");
  RequireAtLeastOne(data_chunk_length, field, "data_chunk_length");
  if (num_steps() % data_chunk_length != 0)
    ThrowInvalid(
        std::string(field) + ".data_chunk_length",
        "must divide num_threads·num_agents·episode_length = " + std::to_string(num_steps()) +
            " (got " + std::to_string(data_chunk_length) + ")");
}

ChunkStep ChunkLayout::StepOfFlat(Index flat) const {
  MNEMO_CHECK(0 <= flat && flat < num_steps())
      << "ChunkLayout::StepOfFlat: flat step " << flat << " of " << num_steps();
  ChunkStep step;
  step.flat = flat;
  step.sequence = static_cast<int>(flat / episode_length);  // q = flat div T
  step.time = static_cast<int>(flat % episode_length);      // t = flat mod T
  step.thread = step.sequence / num_agents;                 // q = e·N + i
  step.agent = step.sequence % num_agents;
  return step;
}

Index ChunkLayout::RolloutColumn(Index flat) const {
  const ChunkStep s = StepOfFlat(flat);
  return (Index{s.time} * num_threads + s.thread) * num_agents + s.agent;  // [t][e][agent]
}

ChunkLayout MakeChunkLayout(int num_threads,
                            int num_agents,
                            int episode_length,
                            int data_chunk_length) {
  ChunkLayout layout;
  layout.num_threads = num_threads;
  layout.num_agents = num_agents;
  layout.episode_length = episode_length;
  layout.data_chunk_length = data_chunk_length;
  layout.Validate();
  return layout;
}

void GatherChunkSteps(const ChunkLayout& layout,
                      std::span<const int> chunks,
                      const Eigen::Ref<const Eigen::MatrixXf>& rollout,
                      Eigen::Ref<Eigen::MatrixXf> out,
                      std::string_view field) {
  layout.Validate();
  RequireChunks(layout, chunks);
  RequireRolloutColumns(layout, rollout.cols(), field);
  const Index k_count = static_cast<Index>(chunks.size());
  const int length = layout.data_chunk_length;
  RequireShape(out.rows(), out.cols(), rollout.rows(), length * k_count, "out");
  for (Index k = 0; k < k_count; ++k) {
    const Index start = layout.FlatStart(chunks[k]);
    for (int s = 0; s < length; ++s)  // column s·K + k ← step s of chunk k
      out.col(s * k_count + k) = rollout.col(layout.RolloutColumn(start + s));
  }
}

void GatherChunkInitialStates(const ChunkLayout& layout,
                              std::span<const int> chunks,
                              const Eigen::Ref<const Eigen::MatrixXf>& rollout_hidden,
                              Eigen::Ref<Eigen::MatrixXf> out,
                              std::string_view field) {
  layout.Validate();
  RequireChunks(layout, chunks);
  RequireRolloutColumns(layout, rollout_hidden.cols(), field);
  const Index k_count = static_cast<Index>(chunks.size());
  RequireShape(out.rows(), out.cols(), rollout_hidden.rows(), k_count, "out");
  for (Index k = 0; k < k_count; ++k)  // the state stored for the chunk's first step
    out.col(k) = rollout_hidden.col(layout.RolloutColumn(layout.FlatStart(chunks[k])));
}

void GatherChunkMasks(const ChunkLayout& layout,
                      std::span<const int> chunks,
                      const Eigen::Ref<const Eigen::MatrixXf>& rollout_masks,
                      Eigen::Ref<Eigen::MatrixXf> out,
                      std::string_view field) {
  layout.Validate();
  RequireChunks(layout, chunks);
  RequireRolloutColumns(layout, rollout_masks.cols(), field);
  if (rollout_masks.rows() != 1)
    ThrowInvalid(field, "must have one row (got " + std::to_string(rollout_masks.rows()) + ")");
  const Index k_count = static_cast<Index>(chunks.size());
  const int length = layout.data_chunk_length;
  RequireShape(out.rows(), out.cols(), length, k_count, "out");
  for (Index k = 0; k < k_count; ++k) {
    const Index start = layout.FlatStart(chunks[k]);
    for (int s = 0; s < length; ++s)  // mask(s, k) = mask of step s of chunk k
      out(s, k) = rollout_masks(0, layout.RolloutColumn(start + s));
  }
}

void ScatterChunkSteps(const ChunkLayout& layout,
                       std::span<const int> chunks,
                       const Eigen::Ref<const Eigen::MatrixXf>& chunk_major,
                       Eigen::Ref<Eigen::MatrixXf> rollout,
                       std::string_view field) {
  layout.Validate();
  RequireChunks(layout, chunks);
  RequireRolloutColumns(layout, rollout.cols(), field);
  const Index k_count = static_cast<Index>(chunks.size());
  const int length = layout.data_chunk_length;
  RequireShape(chunk_major.rows(), chunk_major.cols(), rollout.rows(), length * k_count,
               "chunk_major");
  for (Index k = 0; k < k_count; ++k) {
    const Index start = layout.FlatStart(chunks[k]);
    for (int s = 0; s < length; ++s)
      rollout.col(layout.RolloutColumn(start + s)) = chunk_major.col(s * k_count + k);
  }
}

Eigen::Index ChunkMiniBatchSize(const ChunkLayout& layout, int num_mini_batch) {
  layout.Validate();
  if (num_mini_batch < 1 || num_mini_batch > layout.num_chunks())
    ThrowInvalid("num_mini_batch",
                 "must be in [1, num_chunks = " + std::to_string(layout.num_chunks()) + "] (got " +
                     std::to_string(num_mini_batch) + ")");
  return layout.num_chunks() / num_mini_batch;  // M = num_chunks div num_mini_batch
}

void ShuffleChunks(const ChunkLayout& layout,
                   int num_mini_batch,
                   Rng& rng,
                   std::vector<int>& order) {
  ChunkMiniBatchSize(layout, num_mini_batch);  // validates
  order.resize(static_cast<std::size_t>(layout.num_chunks()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  // Fisher–Yates: for i = n − 1 … 1 swap entry i with a uniform j ∈ {0, …, i}
  for (std::size_t i = order.size(); i-- > 1;)
    std::swap(order[i], order[static_cast<std::size_t>(rng.Below(i + 1))]);
}

}  // namespace mnemo::agents
