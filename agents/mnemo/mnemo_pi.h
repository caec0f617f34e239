// Mnemo-π inside PPO (the paper's Alg. 3; §4.2 eq. 13–17; retrieval eq. 14, 19–21, 58; App. C): a
// PolicyAnchor (agents/ppo/policy_anchor.h) that changes PPO's loss with the alignment π^align of
// eq. 15 between the current policy and the history aggregate π_hist retrieved from the
// distribution memory H. One PPO iteration (1-based `iteration`) is
//
//   PrepareRollout(ppo, buffer, iteration)   with θ = θ_old, after the rollout, before Update:
//     1. π_θold(·|s_j) at every rollout column j (ppo.actor() forward on buffer.obs(),
//     ppo.log_std())
//     2. when the coupling is on (iteration mod period = 0, Alg. 3 line 13; and H not empty):
//        retrieval and π_hist(·|s_j) (line 14–15, 17–18, 21; batched::RetrieveHistoryBatch),
//        the alignment (eq. 15; batched::Align*Batch) or the literal fusion (lines 16–30;
//        batched::Alg3*FuseBatch), and what Apply needs per column (below), once per rollout
//   ppo.Update(buffer, rng, &anchor)          Apply, once per minibatch, reads column indices
//   Store()                                   (s_j, π_θold(·|s_j)) of the prepared rollout into H
//                                             (line 12 / 33; `store_per_iteration` columns)
//
// The forms (MnemoPiForm; proofs_notes/mnemo-pi-agent.md says why the default is the default):
//   kAlignRatio   (default) r_j = π_θ(a_j|s_j) / π^align(a_j|s_j): Apply writes
//                 ℓ_j = log π^align(a_j|s_j) into the ratio's denominator (the reading R3 of
//                 proofs_notes/eq17.md; with π^align = π_θold it is PPO exactly).
//   kAlignKLPenalty PPO's own ratio plus P = c · mean_j KL(π_θ(·|s_j) ‖ π^align(·|s_j)) (the
//                 unbiased variant of eq17.md's caveat; App. C's direction of the KL).
//   kLiteralEq17  LITERAL eq. 17: r_j = π_hist(a_j|s_j) / π_θold(a_j|s_j), a constant of θ. The
//                 ratio's value enters L_pg, approx_kl and clipfrac; the policy gradient of the
//                 surrogate is zero (PolicyAnchorOutput::ratio_constant), so only the value and
//                 entropy terms move θ (eq17.md R1: ill-posed).
//   kLiteralAlg3  LITERAL Alg. 3 line 32: r_j = π_θ(a_j|s_j) / π^fuse(a_j|s_j), π^fuse the Sinkhorn
//                 fusion of lines 16–30 (Gaussian: samples from the anchor's own Rng; categorical:
//                 p̃ = normalise(P*ᵀ p_θ)); alg3-fusion.md: π^fuse is not eq. 15's alignment.
// With the coupling off (an iteration not divisible by `period`, an empty memory, ρ = +∞ for the
// alignment forms) Apply leaves the output untouched: the Update is PPO's, bit for bit.
//
// Allocation: Apply never allocates (everything it reads was prepared per rollout column);
// PrepareRollout and Store allocate only on their first call with a given rollout size.
// Randomness: only kLiteralAlg3's Gaussian sampling, from the anchor's own Rng (seeded by
// `fusion_seed`, saved and loaded with the rest).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string_view>

#include "agents/mnemo/batched_alignment.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/distribution_memory.h"
#include "agents/ppo/policy_anchor.h"
#include "core/rng.h"
#include "reference/evolution_trace.h"
#include "reference/gaussian_barycenter.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"

namespace mnemo::agents {

class PPO;
class RolloutBuffer;

enum class MnemoPiForm {
  kAlignRatio,      ///< π_θ / π^align in the clipped ratio (default)
  kAlignKLPenalty,  ///< PPO's ratio + c · KL(π_θ ‖ π^align)
  kLiteralEq17,     ///< LITERAL eq. 17: π_hist / π_θold, constant in θ
  kLiteralAlg3,     ///< LITERAL Alg. 3 line 32: π_θ / π^fuse (Sinkhorn fusion)
};

// Start from Default(), LiteralEq17() or LiteralAlg3(): a value-initialised MnemoPiOptions{} holds
// the member defaults below, which are Default()'s.
struct MnemoPiOptions {
  /// How π^align (or π_hist) enters the loss. Default() kAlignRatio.
  MnemoPiForm form = MnemoPiForm::kAlignRatio;
  /// H: capacity M, eviction, reservoir seed (reference/evolution_trace.h). Default() M = 1024,
  /// FIFO, seed 0.
  EvolutionTraceOptions memory = {1024, Eviction::kFifo, 0};
  /// κ, weighting, τ, k (reference/retrieval.h). Default() euclidean κ (eq. 59), softmax τ = 1
  /// (eq. 58) over the top k = 16.
  RetrievalOptions retrieval = DefaultRetrieval();
  /// π_hist: the barycentre of Alg. 3 line 18 (needed by eq. 15's closed form and by Alg. 3's
  /// sampling) or eq. 14's mixture (kLiteralEq17 only, Gaussian). Default() kBarycenter.
  HistoryForm history = HistoryForm::kBarycenter;
  /// ρ of eq. 15 (> 0, +∞ = memory off) and the KL's direction (forward = eq. 15 as written;
  /// reverse = App. C, Gaussian only). Default() ρ = 4, forward (mnemo-pi-agent.md: the anchor's
  /// log-ratio at θ_old stays inside PPO's clip band for histories up to ~0.6σ away).
  batched::AlignmentOptions alignment = {4.0, ProxKL::kForward};
  /// d of Alg. 3 line 13, >= 1: the coupling runs on iterations with iteration mod d = 0.
  /// Default() 1 (every iteration; the paper gives no value).
  int period = 1;
  /// States stored per iteration: evenly spaced rollout columns ⌊i·TN/n⌋, i = 0 … n − 1, of the
  /// TN rollout states (all of them when n = 0 or n >= TN). Default() 256 (M = 1024 then spans
  /// the last four iterations).
  std::size_t store_per_iteration = 256;
  /// Alg. 3's order: line 12 pushes (s_t, θ_t) BEFORE line 14 retrieves, so the rollout's own
  /// pairs are retrieved too (Store() is then a no-op). Default() false: retrieval first.
  bool store_before_retrieval = false;
  /// c > 0 of kAlignKLPenalty. Default 1 (ours; the paper has no penalty form).
  double penalty_coef = 1.0;
  /// kLiteralAlg3 categorical: Sinkhorn of line 24 (reference/sinkhorn.h defaults: ε 0.1, log
  /// domain, tol 1e-9, 1000 sweeps).
  SinkhornOptions sinkhorn;
  /// kLiteralAlg3 Gaussian: n samples, ε, line 27's transport reading (default: as written).
  batched::SampleFusionOptions sample_fusion;
  /// Seed of the anchor's Rng for kLiteralAlg3's Gaussian samples. Default 0.
  std::uint64_t fusion_seed = 0;

  static RetrievalOptions DefaultRetrieval();
  // The form this project defends (proofs_notes/mnemo-pi-agent.md): the member defaults above.
  static MnemoPiOptions Default();
  // LITERAL eq. 17: r = π_hist/π_θold with eq. 14's mixture π_hist; retrieval and order as Alg. 3
  // (mixed κ of eq. 19, line 15's exp_distance weights, top-k, push before retrieve); the rest as
  // Default().
  static MnemoPiOptions LiteralEq17();
  // LITERAL Alg. 3: π^fuse of lines 16–30 in the ratio (line 32), barycentre π_hist (line 18),
  // retrieval and order as LiteralEq17(); Sinkhorn and sample settings as their structs'
  // defaults.
  static MnemoPiOptions LiteralAlg3();

  // InvalidArgument "<field>.<member>: <problem> (got <value>)", e.g.
  // "mnemo_pi.period: must be >= 1 (got 0)".
  void Validate(std::string_view field = "mnemo_pi") const;
};

// One PPO iteration's Mnemo-π: means over the rollout states. When inactive, the anchor's
// fields are 0; iteration, memory_size and policy_entropy are always filled.
struct MnemoPiStats {
  std::int64_t iteration = 0;       ///< PrepareRollout's iteration (0 before the first)
  bool active = false;              ///< the coupling changed this iteration's loss
  double w2 = 0.0;                  ///< mean W_2(π_θold, π^align) (categorical: √OT_C)
  double kl_align_old = 0.0;        ///< mean KL(π^align ‖ π_θold) (eq. 15's term)
  double kl_old_align = 0.0;        ///< mean KL(π_θold ‖ π^align) (App. C's / the penalty's)
  double retrieval_distance = 0.0;  ///< mean Σ_{i∈I_k} w_i ‖s_j − s_i‖
  double nearest_distance = 0.0;    ///< mean min_{i∈I_k} ‖s_j − s_i‖
  double memory_size = 0.0;         ///< |H| at retrieval
  double anchor_entropy = 0.0;      ///< mean entropy of π^align (kLiteralEq17: of π_hist's
                                    ///< barycentre / moments; Gaussian: differential entropy)
  double policy_entropy = 0.0;      ///< mean entropy of π_θold (the same units)
  double anchor_log_ratio = 0.0;  ///< mean |log π_θold(a_j|s_j) − ℓ_j|: the ratio's offset at θ_old
  /// Alignment / fusion failures and non-finite ℓ_j at preparation (per column), plus Apply's
  /// overflow fallbacks (log π_θ − ℓ_j > 30: PPO's denominator kept; per column and epoch).
  std::int64_t failures = 0;
};

class MnemoPi final : public PolicyAnchor {
 public:
  // action_dim: the Gaussian dimension or the number of discrete actions (as PPO's constructor).
  // Validates (InvalidArgument "mnemo_pi.…"; obs_dim / action_dim >= 1; a reverse KL or a mixture
  // history where the kind or form does not allow it).
  MnemoPi(PolicyKind kind, int obs_dim, int action_dim, MnemoPiOptions options);

  // Before PPO::Update(buffer, rng, this), with θ = θ_old: computes π_θold at every rollout state
  // (through ppo.actor() and ppo.log_std()), and every period-th call retrieves/aligns and
  // prepares what Apply needs per rollout column. `iteration` is 1-based (InvalidArgument
  // "mnemo_pi.iteration" otherwise; "mnemo_pi.buffer" / "mnemo_pi.ppo" on a shape mismatch).
  void PrepareRollout(PPO& ppo, const RolloutBuffer& buffer, std::int64_t iteration);
  // The same for any actor of this policy kind (MAPPO's shared actor, agents/mappo/mappo.h):
  // the TN rollout columns' states (obs_dim × TN), actions (action rows × TN), rollout
  // log π_θold(a|s) (1 × TN), the actor's distribution parameters at those states with θ = θ_old
  // (the Gaussian mean, act × TN, or the logits, n × TN) and the Gaussian's log-std (act; empty
  // for categorical). PrepareRollout(ppo, buffer, k) is this with ppo.actor()'s forward pass.
  void PrepareRollout(const Eigen::Ref<const Eigen::MatrixXf>& states,
                      const Eigen::Ref<const Eigen::MatrixXf>& actions,
                      const Eigen::Ref<const Eigen::MatrixXf>& log_probs,
                      const Eigen::Ref<const Eigen::MatrixXf>& distribution,
                      const Eigen::Ref<const Eigen::VectorXf>& log_std,
                      std::int64_t iteration);
  // The seam (policy_anchor.h). Reads in.indices into the prepared columns; a column outside the
  // prepared rollout is InvalidArgument "mnemo_pi.indices". Does nothing when inactive.
  void Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) override;
  // After the update: stores (s, π_θold(·|s)) of the prepared rollout into H (once per
  // PrepareRollout; a second call, or a call before any PrepareRollout, does nothing).
  void Store();

  const MnemoPiStats& last_stats() const { return stats_; }
  const MnemoPiOptions& options() const { return options_; }
  std::size_t memory_size() const { return memory_.size(); }
  const batched::DistributionMemory& memory() const { return memory_; }
  // The prepared ratio denominators ℓ_j (1 × TN; kAlignRatio / kLiteralAlg3 / kLiteralEq17's
  // log π_hist − log π_θold) and π^align per column (for tests and logging).
  const Eigen::MatrixXf& prepared_log_probs() const { return anchor_logp_; }
  const batched::AlignmentBatch& alignment() const { return align_; }
  bool active() const { return active_; }

  // Everything for an exact resume (record tag "MNEMO-PI" v1, then agents/nn's binary fields):
  // kind, sizes and the options that shape the state (checked on Load: InvalidArgument naming the
  // field), the memory, the Rng, the prepared rollout (π_θold, π^align, ℓ, flags) and the stats.
  // Load is all-or-nothing.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void PrepareAnchors(const Eigen::Ref<const Eigen::MatrixXf>& acts,
                      const Eigen::Ref<const Eigen::MatrixXf>& old_logp);
  void StoreColumns();

  PolicyKind kind_;
  int obs_dim_, action_dim_;
  MnemoPiOptions options_;
  batched::DistributionMemory memory_;
  Rng fusion_rng_;
  batched::RetrievalWorkspace retrieval_ws_;
  batched::AlignmentWorkspace align_ws_;
  batched::HistoryBatch history_;
  batched::AlignmentBatch align_;
  // The prepared rollout (TN columns).
  Eigen::MatrixXf states_;           // obs_dim × TN
  Eigen::MatrixXf old_mean_;         // Gaussian: act × TN, μ_θold
  Eigen::MatrixXf old_std_;          // Gaussian: act × TN, σ_θold (broadcast)
  Eigen::MatrixXf old_probs_;        // categorical: n × TN
  Eigen::MatrixXf old_log_softmax_;  // categorical: n × TN
  Eigen::VectorXi action_index_;     // categorical actions as indices (literal eq. 17)
  Eigen::MatrixXf align_log_;       // penalty: log σ^align (Gaussian) or log p^align (categorical)
  Eigen::MatrixXd anchor_log_std_;  // Gaussian: log s of the anchor in double (the diagnostics)
  Eigen::MatrixXf anchor_logp_;  // 1 × TN, ℓ_j (ratio forms) or log π_hist − log π_θold (eq. 17)
  Eigen::VectorXf hist_logp_;                         // scratch for HistoryLogDensityBatch
  Eigen::MatrixXf store_states_, store_a_, store_b_;  // Store's gathered columns
  std::int64_t iteration_ = 0;
  Eigen::Index prepared_cols_ = 0;
  bool active_ = false;
  bool pending_store_ = false;
  MnemoPiStats stats_;
};

const char* ToString(MnemoPiForm form);
// "align_ratio", "align_kl_penalty", "literal_eq17", "literal_alg3".
MnemoPiForm ParseMnemoPiForm(std::string_view name, std::string_view field = "form");

}  // namespace mnemo::agents
