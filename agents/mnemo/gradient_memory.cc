#include "agents/mnemo/gradient_memory.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "agents/mnemo/float_checks.h"
#include "core/errors.h"

namespace mnemo::batched {

GradientMemory::GradientMemory(Eigen::Index state_dim,
                               Eigen::Index action_dim,
                               EvolutionTraceOptions options)
    : options_(options), rng_(options.seed) {
  RequireNonEmpty(state_dim, "state_dim");
  RequireNonEmpty(action_dim, "action_dim");
  if (options_.capacity > std::numeric_limits<std::uint32_t>::max())
    ThrowInvalid("capacity", fmt::format("must be < 2^32 (got {})", options_.capacity));
  const auto m = static_cast<Eigen::Index>(options_.capacity);
  keys_.setZero(m, state_dim);     // preallocated M × d_s
  values_.setZero(m, action_dim);  // preallocated M × d_a
  key_sq_norm_.setZero(m);
  key_norm_.setZero(m);
}

void GradientMemory::Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
                            const Eigen::Ref<const Eigen::MatrixXf>& gradients) {
  RequireSize(states.rows(), state_dim(), "states rows");
  RequireSize(gradients.rows(), action_dim(), "gradients rows");
  RequireSize(gradients.cols(), states.cols(), "gradients cols");
  RequireColumnsFloat32Safe(states, "states");
  RequireColumnsFloat32Safe(gradients, "gradients");
  const std::size_t capacity = options_.capacity;
  for (Eigen::Index j = 0; j < states.cols(); ++j) {
    ++pushes_;                    // the pushes_-th pair, as EvolutionTrace::Push counts
    if (capacity == 0) continue;  // M = 0 keeps nothing
    if (size_ < capacity) {
      Store(size_++, states, gradients, j);  // not full: append
      continue;
    }
    if (options_.eviction == Eviction::kFifo) {
      Store(head_, states, gradients, j);  // overwrite the oldest
      head_ = (head_ + 1) % capacity;
      continue;
    }
    // reservoir (algorithm R): keep the pushes_-th pair with probability M / pushes_
    const std::uint64_t slot = rng_.Below(pushes_);
    if (slot < capacity) Store(static_cast<std::size_t>(slot), states, gradients, j);
  }
}

void GradientMemory::Store(std::size_t slot,
                           const Eigen::Ref<const Eigen::MatrixXf>& states,
                           const Eigen::Ref<const Eigen::MatrixXf>& gradients,
                           Eigen::Index column) {
  const auto row = static_cast<Eigen::Index>(slot);
  double sq = 0.0;
  for (Eigen::Index r = 0; r < states.rows(); ++r) {
    const float x = states(r, column);
    keys_(row, r) = x;                                      // s_i
    sq += static_cast<double>(x) * static_cast<double>(x);  // ‖s_i‖² in double
  }
  for (Eigen::Index r = 0; r < gradients.rows(); ++r)
    values_(row, r) = gradients(r, column);  // ∇_i
  key_sq_norm_(row) = static_cast<float>(sq);
  key_norm_(row) = static_cast<float>(std::sqrt(sq));
}

void GradientMemory::Clear() {
  size_ = 0;
  head_ = 0;
  pushes_ = 0;
  rng_.Seed(options_.seed);
}

void GradientMemory::RestoreState(const Eigen::Ref<const Eigen::MatrixXf>& states,
                                  const Eigen::Ref<const Eigen::MatrixXf>& gradients,
                                  std::size_t head,
                                  std::uint64_t pushes) {
  RequireSize(states.rows(), state_dim(), "states rows");
  RequireSize(gradients.rows(), action_dim(), "gradients rows");
  RequireSize(gradients.cols(), states.cols(), "gradients cols");
  RequireColumnsFloat32Safe(states, "states");
  RequireColumnsFloat32Safe(gradients, "gradients");
  const auto n = static_cast<std::size_t>(states.cols());
  if (n > options_.capacity)
    ThrowInvalid("states cols",
                 fmt::format("must be <= capacity {} (got {})", options_.capacity, n));
  const bool ring = options_.eviction == Eviction::kFifo && n == options_.capacity && n > 0;
  if (ring ? head >= n : head != 0)
    ThrowInvalid("head", fmt::format("is not a valid FIFO head for {} of {} items (got {})", n,
                                     options_.capacity, head));
  if (pushes < n) ThrowInvalid("pushes", fmt::format("must be >= {} items (got {})", n, pushes));
  for (std::size_t slot = 0; slot < n; ++slot)
    Store(slot, states, gradients, static_cast<Eigen::Index>(slot));
  size_ = n;
  head_ = head;
  pushes_ = pushes;
}

std::size_t GradientMemory::Slot(std::size_t logical) const {
  MNEMO_CHECK(logical < size_) << "index " << logical << " of " << size_;
  if (options_.eviction == Eviction::kFifo && size_ == options_.capacity)
    return (head_ + logical) % options_.capacity;  // ring: head_ is the oldest
  return logical;
}

std::size_t GradientMemory::Logical(std::size_t slot) const {
  MNEMO_CHECK(slot < size_) << "slot " << slot << " of " << size_;
  if (options_.eviction == Eviction::kFifo && size_ == options_.capacity)
    return (slot + options_.capacity - head_) % options_.capacity;
  return slot;
}

}  // namespace mnemo::batched
