// The gradient memory H of Mnemo-G (Alg. 2 lines 3 and 18; Definition 4.1, eq. 6–7) in float32:
// (state s_i, action-gradient ∇_i = ∇_a Q(s_i, a)) pairs with a fixed capacity M, for the training
// loop. It is the float, preallocated twin of reference/evolution_trace.h's
// EvolutionTrace<Eigen::VectorXd> and keeps exactly its eviction rules and its item order:
//
//   kFifo       once full, the oldest item is overwritten (a ring buffer);
//   kReservoir  Vitter's algorithm R: the n-th pair (n > M) replaces slot j = rng.Below(n) when
//               j < M, with the memory's own mnemo::Rng seeded from EvolutionTraceOptions::seed —
//               the same draws, in the same order, as EvolutionTrace;
//   M = 0       every pair is dropped.
//
// Storage: keys (M × d_s) and values (M × d_a), column-major float, allocated once in the
// constructor; slot i holds one pair in row i. Also per slot ‖s_i‖² and ‖s_i‖ (computed in double,
// stored as float), which the batched retrieval's ‖q‖² + ‖k‖² − 2 qᵀk needs. Insert is O(1) per
// pair and never allocates.
//
// Logical index (the reference's item index): 0 = oldest .. size()−1 = newest under FIFO, the slot
// under reservoir. Retrieval breaks score ties by the logical index, as reference/retrieval.h does.
//
// Preconditions on inserted pairs (InvalidArgument naming "states" / "gradients"): finite entries,
// the memory's dimensions, and ‖s‖² and ‖∇‖² below kMaxSquaredNorm so that every float32 quantity
// the retrieval derives from them (‖q − k‖² ≤ (‖q‖ + ‖k‖)², products) stays finite.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "core/rng.h"
#include "reference/evolution_trace.h"

namespace mnemo::batched {

// ‖x‖² above this is refused for states, gradients and queries: 4·kMaxSquaredNorm and its
// products stay far below FLT_MAX ≈ 3.4e38.
inline constexpr double kMaxSquaredNorm = 1e36;

class GradientMemory {
 public:
  // Options: capacity M, eviction, seed, exactly as the reference trace (EvolutionTraceOptions
  // documents the defaults). Throws InvalidArgument naming state_dim / action_dim unless > 0.
  GradientMemory(Eigen::Index state_dim,
                 Eigen::Index action_dim,
                 EvolutionTraceOptions options = {});

  // Stores n pairs (s_j, ∇_j), columns j = 0..n−1 of `states` (d_s × n) and `gradients` (d_a × n),
  // in column order — the same as n calls of EvolutionTrace::Push. The whole batch is validated
  // before anything is stored.
  void Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
              const Eigen::Ref<const Eigen::MatrixXf>& gradients);

  void Clear();  ///< empties the memory and reseeds its Rng, as EvolutionTrace::Clear

  // Checkpoint restore (agents/mnemo/mnemo_g.h's Load): replaces the whole state by slots
  // 0..n−1 = columns of `states` (d_s × n) and `gradients` (d_a × n), the FIFO's oldest slot
  // `head` (0 unless FIFO and n = M) and the push count `pushes` (>= n); the Rng is restored
  // separately (rng().Restore). Throws InvalidArgument naming the argument, changing nothing,
  // on an inconsistent state. The stored norms are recomputed exactly as Insert computes them.
  void RestoreState(const Eigen::Ref<const Eigen::MatrixXf>& states,
                    const Eigen::Ref<const Eigen::MatrixXf>& gradients,
                    std::size_t head,
                    std::uint64_t pushes);

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return options_.capacity; }
  std::uint64_t pushes() const { return pushes_; }  ///< every pair offered, kept or not
  Eigen::Index state_dim() const { return keys_.cols(); }
  Eigen::Index action_dim() const { return values_.cols(); }
  const EvolutionTraceOptions& options() const { return options_; }

  // Logical index ↔ slot (row of keys() / values()).
  std::size_t Slot(std::size_t logical) const;
  std::size_t Logical(std::size_t slot) const;

  // Storage, rows 0..size()−1 in slot order (the rows beyond size() are unused).
  const Eigen::MatrixXf& keys() const { return keys_; }                   ///< M × d_s
  const Eigen::MatrixXf& values() const { return values_; }               ///< M × d_a
  const float* key_squared_norms() const { return key_sq_norm_.data(); }  ///< ‖s_slot‖²
  const float* key_norms() const { return key_norm_.data(); }             ///< ‖s_slot‖

  // The reservoir's Rng (for checkpoints: Rng::Save / Restore).
  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

 private:
  void Store(std::size_t slot,
             const Eigen::Ref<const Eigen::MatrixXf>& states,
             const Eigen::Ref<const Eigen::MatrixXf>& gradients,
             Eigen::Index column);

  EvolutionTraceOptions options_;
  Rng rng_;
  Eigen::MatrixXf keys_;         // M × d_s
  Eigen::MatrixXf values_;       // M × d_a
  Eigen::VectorXf key_sq_norm_;  // M
  Eigen::VectorXf key_norm_;     // M
  std::size_t size_ = 0;
  std::size_t head_ = 0;  // FIFO: the oldest slot once full
  std::uint64_t pushes_ = 0;
};

}  // namespace mnemo::batched
