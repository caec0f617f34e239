// The distribution memory H of Mnemo-π (eq. 13; Alg. 3 lines 3, 6–12 and 33) in float32: pairs
// (state s_i, ξ_i = π_θi(·|s_i)) with a fixed capacity M, where ξ_i is
//
//   kDiagGaussian  θ_i = (μ_i, σ_i) ∈ R^{d_a} × R^{d_a}_{>0}   (Alg. 3 line 8; (B2))
//   kCategorical   θ_i = p_i ∈ Δ^{n−1}, n actions             (Alg. 3 line 10)
//
// It is a GradientMemory (gradient_memory.h) whose value rows hold the distribution's parameters —
// [μ_i, σ_i] (2 d_a entries) or p_i (n entries) — so it keeps exactly the reference trace's
// eviction rules (FIFO ring, reservoir with its own seeded Rng, M = 0 keeps nothing), its logical
// order (0 = oldest under FIFO) and its preallocated storage, and batched_retrieval.h's
// RetrieveBatch runs on it unchanged: Σ_i w_i [μ_i, σ_i] is the barycentre of Alg. 3 line 18 and
// Σ_i w_i p_i the p_hist of line 21.
//
// Preconditions on inserted items (InvalidArgument naming the argument and the column):
//   states  d_s × n, finite, ‖s‖² <= kMaxSquaredNorm;
//   means   d_a × n, finite; stds d_a × n, finite and > 0; ‖μ‖² + ‖σ‖² <= kMaxSquaredNorm;
//   probs   n_actions × n, entries finite and >= 0, |Σ_i p_i − 1| <= ProbabilitySumTolerance(n)
//           (float32 rounding of a softmax: 1e-5 + 4 n 2⁻²⁴), stored as given (the aggregate and
//           the alignment renormalise in double, as the reference's preconditions ask).
// The whole batch is validated before anything is stored. Insert does not allocate after its
// first call with a given batch size (a staging buffer for [μ, σ] grows once).
//
// Save / Load: record tag "MNEMO-PM" v1, then agents/nn's little-endian binary fields: the kind,
// the sizes and the options (checked on Load: InvalidArgument naming the field, e.g.
// "distribution_memory.capacity"), the slots in slot order, the FIFO head, the push count and the
// reservoir Rng. A loaded memory is bit-identical to the saved one and continues identically;
// Load changes nothing on error.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string_view>

#include "agents/mnemo/gradient_memory.h"
#include "reference/evolution_trace.h"

namespace mnemo::batched {

enum class PolicyKind { kDiagGaussian, kCategorical };

// |Σ p − 1| allowed for a float32 probability vector of n entries.
double ProbabilitySumTolerance(Eigen::Index n);

class DistributionMemory {
 public:
  // action_dim: d_a for kDiagGaussian, the number of actions n for kCategorical (>= 1; >= 2 makes
  // sense for a categorical policy but 1 is accepted). Throws InvalidArgument naming state_dim /
  // action_dim unless > 0, and capacity unless < 2^32.
  DistributionMemory(PolicyKind kind,
                     Eigen::Index state_dim,
                     Eigen::Index action_dim,
                     EvolutionTraceOptions options = {});

  // Gaussian items: columns j of states (d_s × n), means (d_a × n), stds (d_a × n), in column order
  // (n pushes of Alg. 3 line 12). Throws InvalidArgument "kind" on a categorical memory.
  void Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
              const Eigen::Ref<const Eigen::MatrixXf>& means,
              const Eigen::Ref<const Eigen::MatrixXf>& stds);
  // Categorical items: states (d_s × n), probs (n_actions × n). Throws "kind" on a Gaussian memory.
  void Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
              const Eigen::Ref<const Eigen::MatrixXf>& probs);

  void Clear() { items_.Clear(); }  ///< empties the memory and reseeds its Rng

  PolicyKind kind() const { return kind_; }
  std::size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  std::size_t capacity() const { return items_.capacity(); }
  std::uint64_t pushes() const { return items_.pushes(); }
  Eigen::Index state_dim() const { return items_.state_dim(); }
  Eigen::Index action_dim() const { return action_dim_; }  ///< d_a, or the number of actions
  const EvolutionTraceOptions& options() const { return items_.options(); }

  // The underlying memory: keys = states (M × d_s), values = [μ, σ] (M × 2 d_a) or p (M × n), in
  // slot order; Slot / Logical convert indices. RetrieveBatch takes it directly.
  const GradientMemory& items() const { return items_; }

  // Item `logical` (0 = oldest under FIFO): its state, mean / std (Gaussian) or probabilities
  // (categorical), copied out (for inspection and tests: these allocate). MNEMO_CHECK on a wrong
  // kind or index.
  Eigen::VectorXf State(std::size_t logical) const;
  Eigen::VectorXf Mean(std::size_t logical) const;
  Eigen::VectorXf Std(std::size_t logical) const;
  Eigen::VectorXf Probs(std::size_t logical) const;

  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  PolicyKind kind_;
  Eigen::Index action_dim_;
  GradientMemory items_;
  Eigen::MatrixXf staging_;  // [μ; σ], 2 d_a × n, for Insert
};

const char* ToString(PolicyKind kind);
// "gaussian" or "categorical" (Alg. 3 line 2's dist_type).
PolicyKind ParsePolicyKind(std::string_view name, std::string_view field = "dist_type");

}  // namespace mnemo::batched
