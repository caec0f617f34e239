// The Mnemo-π seam of PPO (the paper's Alg. 3 and eq. 17): a PolicyAnchor sees every minibatch of
// a PPO update with the CURRENT distribution parameters and may change the loss in two ways.
//
//   (a) Ratio anchor. It may replace the denominator of the probability ratio: PPO's
//         r_i = exp(log π_θ(a_i|s_i) − log π_θold(a_i|s_i))
//       becomes r_i = exp(log π_θ(a_i|s_i) − ℓ_i) with ℓ_i the anchor's log-probabilities, e.g.
//       ℓ_i = log π^align(a_i|s_i), the reading π_θ/π^align of eq. 17 that
//       proofs_notes/eq17.md shows reduces to PPO when π^align = π_θold. ℓ is a constant of the
//       loss (no gradient flows through it); the clipped surrogate, approx_kl and clipfrac all use
//       this r.
//   (b) Penalty. It may add a term P(mean, log_std) (Gaussian) or P(logits) (categorical) to the
//       minibatch loss, e.g. a KL or W2 penalty toward π^align, and hands PPO its gradient with
//       respect to the distribution parameters; PPO backpropagates it into θ together with the
//       surrogate's (before the one global gradient-norm clip). P includes its own coefficient and
//       its own averaging over the minibatch: PPO adds it as it comes.
//   (c) Constant ratio. Setting `ratio_constant` makes r_i = exp(log π_θ − ℓ_i) a constant of the
//       loss: its value still enters L_pg, approx_kl and clipfrac, but no gradient flows from the
//       surrogate into θ (the LITERAL eq. 17, whose ratio π_hist/π_θt does not depend on θ:
//       proofs_notes/eq17.md R1). Only the value, entropy and penalty terms then move θ.
//
// Calling protocol: once per minibatch, after the actor's forward pass and before any gradient is
// formed. On entry `out.ratio_log_probs` holds the old log-probs (so an anchor that does not
// touch it changes nothing), `out.penalty_active` is false, `out.penalty` 0 and the gradient
// blocks are zero. The anchor may overwrite ratio_log_probs, and, for a penalty, set
// penalty_active, penalty, and ADD its gradient to the block of its policy kind (grad_mean and
// grad_log_std, or grad_logits). PPO reads the penalty's gradient only when penalty_active is set,
// so an anchor without a penalty gives bit-identical results to no anchor. Every view lives for
// the call only. The anchor must not allocate if Update is to stay allocation-free.
#pragma once

#include <cstdint>
#include <span>

#include "agents/nn/layers.h"

namespace mnemo::agents {

enum class PolicyKind { kDiagGaussian, kCategorical };

struct PolicyAnchorInput {
  PolicyKind kind = PolicyKind::kDiagGaussian;
  std::int64_t update = 0;  // 1-based count of the PPO update this minibatch belongs to
  int epoch = 0;            // 0-based epoch within the update
  int minibatch = 0;        // 0-based minibatch within the epoch
  // The minibatch's columns of the rollout (RolloutBuffer's flat index t·N + e), B of them: an
  // anchor that prepares per-rollout quantities once (e.g. π^align at every rollout state) reads
  // them by these.
  std::span<const int> indices;
  // The minibatch (B columns).
  nn::ConstMatrixMap states{nullptr, 0, 0};         // obs_dim × B
  nn::ConstMatrixMap actions{nullptr, 0, 0};        // action_dim × B (categorical: 1 × B indices)
  nn::ConstMatrixMap old_log_probs{nullptr, 0, 0};  // 1 × B, log π_θold(a|s) from the rollout
  nn::ConstMatrixMap log_probs{nullptr, 0, 0};      // 1 × B, log π_θ(a|s) under the current θ
  // Current distribution parameters. Gaussian: mean (act × B) and log_std (act × 1), logits
  // empty. Categorical: logits (n × B, raw network outputs) and log_softmax (n × B, normalised
  // log-probabilities), mean and log_std empty.
  nn::ConstMatrixMap mean{nullptr, 0, 0};
  nn::ConstMatrixMap log_std{nullptr, 0, 0};
  nn::ConstMatrixMap logits{nullptr, 0, 0};
  nn::ConstMatrixMap log_softmax{nullptr, 0, 0};
};

struct PolicyAnchorOutput {
  // (a): 1 × B, prefilled with old_log_probs; the ratio's denominator.
  nn::MatrixMap ratio_log_probs{nullptr, 0, 0};
  // (c): false on entry; true = no policy gradient from the surrogate.
  bool ratio_constant = false;
  // (b): the penalty P and its gradient (zero on entry; the anchor adds ∂P/∂·).
  bool penalty_active = false;
  double penalty = 0.0;
  nn::MatrixMap grad_mean{nullptr, 0, 0};     // act × B (Gaussian), else empty
  nn::MatrixMap grad_log_std{nullptr, 0, 0};  // act × 1 (Gaussian), else empty
  nn::MatrixMap grad_logits{nullptr, 0, 0};   // n × B (categorical), else empty
};

class PolicyAnchor {
 public:
  virtual ~PolicyAnchor() = default;
  // See the calling protocol above. May throw (InvalidArgument etc.): the update then stops with
  // θ as the previous minibatch left it.
  virtual void Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) = 0;
};

}  // namespace mnemo::agents
