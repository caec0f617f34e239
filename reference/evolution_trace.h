// Policy evolution trace H_t (Definition 4.1, eq. 6; Appendix D, eq. 25–29).
//
// At optimisation iteration t an evolution sample E_t = (s_t, ξ_t) is logged: a visited state s_t
// and a policy-update signal ξ_t — an action-gradient ∇_a Q(s_t, a) for Mnemo-G (eq. 7), a policy
// distribution π_θt(·|s_t) for Mnemo-π (eq. 13). H_t = {E_i}_{i<=t}, "stored with a fixed capacity
// in practice": this class keeps at most M = capacity items.
//
// Eviction once full (the paper does not say which; FIFO is the default because Alg. 2 line 18 and
// Alg. 3 line 33 say "store ... with fixed capacity" like a replay buffer, which is FIFO):
//   kFifo       the oldest item is overwritten;
//   kReservoir  Vitter's algorithm R: the n-th push (n > M) replaces a uniformly chosen slot with
//               probability M/n, so H is a uniform sample of everything pushed so far.
// Capacity 0 is valid: every push is dropped and the trace stays empty.
//
// Items are indexed 0..size()-1 from oldest to newest under FIFO (index order is slot order under
// reservoir). Retrieval breaks score ties by this index, so it is deterministic.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"

namespace mnemo {

enum class Eviction { kFifo, kReservoir };

// Provenance of the defaults: the paper says the trace has "a fixed capacity" M (Def. 4.1; §4.1
// "With capacity M", Alg. 2 line 18, Alg. 3 line 33) but gives no value and no eviction rule.
struct EvolutionTraceOptions {
  /// M, the fixed capacity (0 keeps nothing). Default 1000: ours (small enough for the oracle and
  /// the tests; the agents set their own); the paper gives no value.
  std::size_t capacity = 1000;
  /// What a push does once the trace is full. Default FIFO: ours (the paper's "store ... with
  /// fixed capacity" reads like a replay buffer, which is FIFO; see the comment above).
  Eviction eviction = Eviction::kFifo;
  /// Seed of the trace's own Rng (reservoir only). Default 0: ours (the paper's run seeds 123,
  /// 321, 666 of §5 are the agents' to pass).
  std::uint64_t seed = 0;
};

template <typename Signal>
class EvolutionTrace {
 public:
  explicit EvolutionTrace(EvolutionTraceOptions options = {})
      : options_(options), rng_(options.seed) {
    items_.reserve(std::min<std::size_t>(options_.capacity, 1u << 16));
  }

  // Logs E_t = (s_t, ξ_t). The state dimension is fixed by the first push.
  void Push(Eigen::VectorXd state, Signal signal) {
    RequireFinite(state, "state");
    if (state_dim_ < 0) state_dim_ = state.size();
    RequireSize(state.size(), state_dim_, "state");
    ++pushes_;
    if (options_.capacity == 0) return;
    if (items_.size() < options_.capacity) {
      items_.emplace_back(std::move(state), std::move(signal));
      return;
    }
    if (options_.eviction == Eviction::kFifo) {
      // ring buffer: head_ is the oldest slot
      items_[head_] = {std::move(state), std::move(signal)};
      head_ = (head_ + 1) % options_.capacity;
      return;
    }
    // reservoir (algorithm R): keep the pushes_-th item with probability M / pushes_
    const std::uint64_t j = rng_.Below(pushes_);
    if (j < options_.capacity) items_[j] = {std::move(state), std::move(signal)};
  }

  std::size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  std::size_t capacity() const { return options_.capacity; }
  std::uint64_t pushes() const { return pushes_; }  ///< every push so far, kept or not
  const EvolutionTraceOptions& options() const { return options_; }

  // i-th item, 0 = oldest under FIFO.
  const Eigen::VectorXd& state(std::size_t i) const { return items_[slot(i)].first; }
  const Signal& signal(std::size_t i) const { return items_[slot(i)].second; }

  // The states as rows of a size() × d_s matrix (the `keys` of retrieval).
  Eigen::MatrixXd States() const {
    Eigen::MatrixXd keys(static_cast<Eigen::Index>(size()), state_dim_ < 0 ? 0 : state_dim_);
    for (std::size_t i = 0; i < size(); ++i) keys.row(static_cast<Eigen::Index>(i)) = state(i);
    return keys;
  }

  void Clear() {
    items_.clear();
    head_ = 0;
    pushes_ = 0;
    state_dim_ = -1;
    rng_.Seed(options_.seed);
  }

 private:
  std::size_t slot(std::size_t i) const {
    MNEMO_CHECK(i < items_.size()) << "index " << i << " of " << items_.size();
    if (options_.eviction == Eviction::kFifo && items_.size() == options_.capacity)
      return (head_ + i) % options_.capacity;
    return i;
  }

  EvolutionTraceOptions options_;
  Rng rng_;
  std::vector<std::pair<Eigen::VectorXd, Signal>> items_;
  std::size_t head_ = 0;
  std::uint64_t pushes_ = 0;
  Eigen::Index state_dim_ = -1;
};

}  // namespace mnemo
