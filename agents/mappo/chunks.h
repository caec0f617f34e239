// Recurrent MAPPO's mini-batch layout (specs/mpe-mappo.md B7, from the authors'
// SharedReplayBuffer.recurrent_generator): the rollout's per-step arrays are flattened in
// (thread, agent, time) order, so sequence q = e·N + i (thread e, agent i) holds flat steps
// q·T … q·T + T − 1, and the flat stream is cut into consecutive chunks of L = data_chunk_length
// steps: chunk c is flat [c·L, c·L + L). A chunk may span two (or more) sequences; the masks
// reset the hidden state where a new one begins (inside a chunk the state is multiplied by
// mask_t before every step, nn/gru.h). Each chunk starts from the hidden state the rollout stored
// for its first step.
//
// Spread (E = 128 threads, N = 3 agents, T = 25, L = 10): 9,600 steps, 960 chunks; chunk 2 =
// flat 20–29 = steps 20–24 of sequence 0 and steps 0–4 of sequence 1, chunk 3 = steps 5–14 and
// chunk 4 = steps 15–24 of sequence 1; the pattern repeats every 50 flat steps (5 chunks, 2
// sequences).
//
// Arrays. A rollout array is features × (S·E·N), time-major as the rollout writes it: column
// (t·E + e)·N + i holds slot t of thread e, agent i ([t][e][agent]); S >= T slots (the buffers
// with a bootstrap slot have S = T + 1; only slots 0 … T − 1 are used). The gathered mini-batch is
// chunk-major in the Gru's layout (nn/gru.h): for chunks k = 0 … K − 1 of the mini-batch, column
// s·K + k is step s of chunk k, so the Gru runs T = L steps for B = K rows; masks come out L × K.
// Masks are a rollout array with one feature (1 × (S·E·N)).
#pragma once

#include <Eigen/Core>
#include <span>
#include <string_view>
#include <vector>

#include "core/rng.h"

namespace mnemo::agents {

// Where one flat step lives.
struct ChunkStep {
  Eigen::Index flat = 0;  // index in the (thread, agent, time) order
  int sequence = 0;       // e·N + i
  int thread = 0;         // e
  int agent = 0;          // i
  int time = 0;           // t, 0 … T − 1
};

struct ChunkLayout {
  int num_threads = 0;        // E, >= 1 (n_rollout_threads; Spread 128)
  int num_agents = 0;         // N, >= 1 (Spread 3)
  int episode_length = 0;     // T, >= 1 (Spread 25)
  int data_chunk_length = 0;  // L, >= 1, must divide E·N·T (config default 10)

  // Throws InvalidArgument("<field>.<member>: …") naming the value, and names
  // data_chunk_length when E·N·T is not a multiple of it.
  void Validate(std::string_view field = "chunks") const;

  Eigen::Index num_sequences() const { return Eigen::Index{num_threads} * num_agents; }  // E·N
  Eigen::Index num_steps() const { return num_sequences() * episode_length; }            // E·N·T
  Eigen::Index num_chunks() const { return num_steps() / data_chunk_length; }  // E·N·T / L
  // The first flat step of chunk c: c·L.
  Eigen::Index FlatStart(Eigen::Index chunk) const { return chunk * data_chunk_length; }
  // The (sequence, thread, agent, time) of a flat step (0 <= flat < num_steps(); MNEMO_CHECK).
  ChunkStep StepOfFlat(Eigen::Index flat) const;
  // Step s (0 <= s < L) of chunk c.
  ChunkStep StepOfChunk(Eigen::Index chunk, int s) const {
    return StepOfFlat(FlatStart(chunk) + s);
  }
  // The column of a flat step in a time-major rollout array: (t·E + e)·N + i.
  Eigen::Index RolloutColumn(Eigen::Index flat) const;
};

// Builds and validates a layout.
ChunkLayout MakeChunkLayout(int num_threads,
                            int num_agents,
                            int episode_length,
                            int data_chunk_length);

// For the mini-batch `chunks` (K chunk indices, each in [0, num_chunks()), InvalidArgument
// naming "chunks[k]" otherwise; repeats are allowed), out = the chunk-major sequences: column
// s·K + k of `out` (features × L·K) is column RolloutColumn(FlatStart(chunks[k]) + s) of
// `rollout` (features × S·E·N, S >= T). InvalidArgument naming `field` when `rollout` does not
// have a whole number S >= T of slots or `out` has the wrong shape. No allocation.
void GatherChunkSteps(const ChunkLayout& layout,
                      std::span<const int> chunks,
                      const Eigen::Ref<const Eigen::MatrixXf>& rollout,
                      Eigen::Ref<Eigen::MatrixXf> out,
                      std::string_view field = "rollout");

// The initial hidden state of each chunk: column k of `out` (H × K) is the rollout's stored hidden
// state (H × S·E·N) at the chunk's first step, RolloutColumn(FlatStart(chunks[k])). The Gru then
// multiplies it by that step's mask, as the authors' code does (hxs · masks[start]).
void GatherChunkInitialStates(const ChunkLayout& layout,
                              std::span<const int> chunks,
                              const Eigen::Ref<const Eigen::MatrixXf>& rollout_hidden,
                              Eigen::Ref<Eigen::MatrixXf> out,
                              std::string_view field = "rollout_hidden");

// The Gru's masks for the mini-batch: out(s, k) (L × K) = rollout_masks(0, RolloutColumn(
// FlatStart(chunks[k]) + s)), rollout_masks being 1 × S·E·N.
void GatherChunkMasks(const ChunkLayout& layout,
                      std::span<const int> chunks,
                      const Eigen::Ref<const Eigen::MatrixXf>& rollout_masks,
                      Eigen::Ref<Eigen::MatrixXf> out,
                      std::string_view field = "rollout_masks");

// The inverse of GatherChunkSteps: column RolloutColumn(FlatStart(chunks[k]) + s) of `rollout`
// ← column s·K + k of `chunk_major`; columns of chunks not listed are left as they are.
void ScatterChunkSteps(const ChunkLayout& layout,
                       std::span<const int> chunks,
                       const Eigen::Ref<const Eigen::MatrixXf>& chunk_major,
                       Eigen::Ref<Eigen::MatrixXf> rollout,
                       std::string_view field = "rollout");

// Per epoch (B7): a fresh uniform permutation of the chunk indices, split into `num_mini_batch`
// groups of M = num_chunks div num_mini_batch: mini-batch g is order[g·M, (g+1)·M). As the
// authors' generator slices rand[i·M:(i+1)·M], the last num_chunks mod num_mini_batch entries of
// the permutation go unused that epoch. `order` is resized to num_chunks (no allocation once it
// has that size); the permutation is Fisher–Yates with Rng::Below (torch.randperm's stream is
// not reproduced; B9). InvalidArgument naming num_mini_batch unless 1 <= num_mini_batch <=
// num_chunks.
Eigen::Index ChunkMiniBatchSize(const ChunkLayout& layout, int num_mini_batch);
void ShuffleChunks(const ChunkLayout& layout,
                   int num_mini_batch,
                   Rng& rng,
                   std::vector<int>& order);

}  // namespace mnemo::agents
