// Mnemo-G inside DDPG / TD3 (the paper's Alg. 2 lines 12–18; §4.1 eq. 7–12, retrieval eq. 14,
// 19–21, 58): an ActionGradientTransform that the deterministic actor update
// (agents/ddpg/deterministic_actor_critic.h) calls with the minibatch states s_b, the actor's
// actions a_b = μ_θ(s_b) and the instantaneous action-gradients ∇_b = ∂Q1/∂a |_(s_b, a_b) (eq. 8).
// One Apply, for the B columns at once (agents/mnemo/'s batched float32 kernels):
//
//   1. retrieval (Alg. 2 line 13; eq. 14, 19–21, 58): ∇^hist_b = Σ_{i∈I_k(q)} w_i ∇_i from the
//      gradient memory H, at q = s_b (query_states = kMinibatch) or at the environment's current
//      state s_t for every column (kEnvironment);
//   2. gate and fusion (line 14; eq. 9–10 or App. B / E eq. 45):
//        β_b = clip(σ(α cos_ε(∇^hist_b, ∇_b)), ε, 1 − ε)   (or a fixed β)
//        kRecursive ∇^all_b = β_b ∇^all_{t−1} + (1 − β_b) ∇_b,  kConvex ∇^all_b = (1 − β_b) ∇_b +
//        β_b ∇^hist_b. Eq. 9 has ONE running direction ∇^all_{t−1} (it is written for one state per
//        actor update); in a minibatch there is no "previous fused direction of column b" (column b
//        is a different state every update), so ∇^all_{t−1} is kept as one d_a vector: the mean
//        over the minibatch of the previous update's fused directions, ∇^all_0 = 0. With B = 1 this
//        is eq. 9 exactly.
//   3. perturbed action (line 15; eq. 11): a_pert,b = a_b + λ_t ∇^all_b / (‖∇^all_b‖ + ε);
//   4. actor direction h_b (line 16), written into `grads` so that the caller's backward pass
//      moves θ along mean_b J_π(s_b) h_b (reference/actor_update.h):
//        kPerturbedCritic (eq. 12)    h_b = ∂Q1/∂a |_(s_b, a_pert,b), through the CriticProbe;
//        kChainRule (App. E eq. 46)   h_b = ∇^all_b;
//        kTargetRegression (line 16)  h_b = a_pert,b − a_b;
//   5. store (line 18): the raw pairs (s, ∇) — the first min(store_per_update, B) minibatch columns
//      (store_states = kMinibatch; the minibatch is a uniform sample of the replay buffer, so its
//      first columns are too), or the one environment pair (s_t, ∇_a Q(s_t, μ(s_t))) handed in by
//      ObserveEnvironmentState(obs, action_gradient) (kEnvironment). Retrieval runs BEFORE the
//      store (line 13 before 18), so an update never retrieves its own pairs.
//
// λ_t's clock t (eq. 11: λ_t = λ_min + (t / T_max)(λ_max − λ_min)): with clock = kCaller, the
// value of the last SetProgress(t) (0 before the first call), e.g. t = environment step with
// perturbation.t_max = total steps, or t = fraction of training done with t_max = 1 (the
// default); with clock = kActorUpdates, t = Apply's actor_update_index (Alg. 2 line 11: "Let t be
// the current actor-update index"), t_max = the run's number of actor updates. A t outside
// [0, t_max] is an error (InvalidArgument naming "mnemo.progress" / "mnemo.perturbation.t_max").
//
// The defaults (Default()) and the literal Alg. 2 preset (LiteralAlg2()) are reasoned in
// proofs_notes/mnemo-g-agent.md.
//
// The seam's limits, and what kEnvironment needs: the CriticProbe evaluates the critic at the
// MINIBATCH states only, and the transform never sees the actor, so ∇_a Q(s_t, μ(s_t)) at the
// environment state cannot be computed inside Apply. Querying at s_t needs s_t alone
// (ObserveEnvironmentState(obs)); storing the environment pair needs its gradient from the caller
// (ObserveEnvironmentState(obs, action_gradient)); Apply throws InvalidArgument naming
// "mnemo.store_states" if it is missing.
//
// Allocation: none in Apply after the first call (the retrieval workspace grows once to the
// memory's capacity); every other buffer is sized in the constructor for batch_size columns (a
// minibatch of another size re-sizes them once).
// Determinism: no randomness except the reservoir eviction's own Rng (EvolutionTraceOptions::seed).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string_view>

#include "agents/ddpg/deterministic_actor_critic.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/gradient_memory.h"
#include "reference/actor_update.h"
#include "reference/evolution_trace.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"

namespace mnemo::agents {

// Which states are queried / stored: the actor update's minibatch states, or the state the
// environment is in (Alg. 2's s_t of line 5).
enum class MnemoStates { kMinibatch, kEnvironment };

// The clock of λ_t (eq. 11): the caller's SetProgress, or the actor-update index (Alg. 2 line 11).
enum class MnemoClock { kCaller, kActorUpdates };

// Start from Default() or LiteralAlg2(): a value-initialised MnemoGOptions{} holds the reference
// structs' own defaults for memory, retrieval and fusion (M = 1000, mixed κ over all items, eq. 9),
// which is neither preset.
struct MnemoGOptions {
  /// H: capacity M, eviction, seed (reference/evolution_trace.h). Default() M = 512 (FIFO, seed
  /// 0).
  EvolutionTraceOptions memory;
  /// κ, weighting, τ, k / k_min / k_max (reference/retrieval.h). Default() euclidean κ (eq. 59),
  /// softmax τ = 1 (eq. 58) over the top k = 16.
  RetrievalOptions retrieval;
  /// form, α, ε of eq. 10, fixed β (reference/gradient_fusion.h). Default() kConvex, gate eq. 10.
  GradientFusionOptions fusion;
  /// h of the actor update (reference/actor_update.h). Default() kChainRule.
  ActorUpdateForm actor_update = ActorUpdateForm::kChainRule;
  /// λ_min, λ_max, T_max, ε of eq. 11 (reference/perturbed_action.h). Default() the reference's.
  PerturbationSchedule perturbation;
  /// Where ∇^hist is retrieved. Default() kMinibatch.
  MnemoStates query_states = MnemoStates::kMinibatch;
  /// Which pairs are stored. Default() kMinibatch.
  MnemoStates store_states = MnemoStates::kMinibatch;
  /// Pairs stored per actor update when store_states = kMinibatch: the first
  /// min(store_per_update, B) columns; >= 1. Default() 256 (all of a CleanRL minibatch).
  int store_per_update = 256;
  /// λ_t's clock. Default() kCaller.
  MnemoClock clock = MnemoClock::kCaller;

  // The form this project defends (proofs_notes/mnemo-g-agent.md, field by field): convex fusion
  // with the gate of eq. 10, the chain-rule actor update, minibatch queries and stores of the whole
  // minibatch, FIFO M = 512, softmax retrieval over the top 16 by the euclidean κ.
  static MnemoGOptions Default();
  // Alg. 2 as written (proofs_notes/mnemo-g-agent.md): eq. 9's recursive fusion, eq. 12's perturbed
  // critic, one (s, ∇) pair stored per actor update, λ_t on the actor-update clock, retrieval as
  // the reference's defaults (mixed κ of eq. 19, softmax eq. 58 over all items), the rest as
  // Default() (the paper gives no capacity, eviction or λ values). The states
  // are the minibatch's (s_t of line 12 read as the actor update's states; see the note).
  static MnemoGOptions LiteralAlg2();

  // InvalidArgument "<field>.<member>: <problem> (got <value>)", e.g.
  // "mnemo.retrieval.temperature: must be > 0 (got -1)".
  void Validate(std::string_view field = "mnemo") const;
};

// What the last Apply did (progress logging, one update).
struct MnemoGStats {
  std::int64_t actor_update_index = -1;  ///< Apply's actor_update_index (−1 before the first)
  double mean_beta = 0.0;                ///< mean_b β_b (eq. 10, or the fixed β)
  double lambda = 0.0;                   ///< λ_t of eq. 11
  double progress = 0.0;                 ///< t of λ_t
  double mean_retrieval_distance = 0.0;  ///< mean over queries of Σ_{i∈I_k} w_i ‖q − s_i‖
  double mean_nearest_distance = 0.0;    ///< mean over queries of min_{i∈I_k} ‖q − s_i‖
  double mean_neighbours = 0.0;          ///< mean |I_k(q)|
  bool memory_was_empty = true;          ///< H had no items at retrieval (∇^hist = 0)
  std::size_t memory_size = 0;           ///< |H| after the store
  std::size_t stored = 0;                ///< pairs offered to H by this Apply
  /// Lemma B.1: across-minibatch variance (1/B) Σ_b ‖x_b − x̄‖² of the fused ∇^all_b and of the
  /// instantaneous ∇_b (B.1's Var d_t vs Var ĝ_t, here over the minibatch's states).
  double fused_variance = 0.0;
  double instantaneous_variance = 0.0;
  double direction_variance = 0.0;  ///< the same for h_b, what the actor receives
};

class MnemoG final : public ActionGradientTransform {
 public:
  // Validates the options (InvalidArgument "mnemo.…") and the sizes ("mnemo.obs_dim", …, >= 1).
  MnemoG(int obs_dim, int action_dim, int batch_size, MnemoGOptions options);

  // s_t, the environment's current observation (for query_states = kEnvironment). Finite, obs_dim.
  void ObserveEnvironmentState(const Eigen::Ref<const Eigen::VectorXd>& obs);
  // s_t and ∇_a Q1(s_t, μ_θ(s_t)) (for store_states = kEnvironment; the caller owns the networks:
  // see the top of this file). The pair is stored by the next Apply, once.
  void ObserveEnvironmentState(const Eigen::Ref<const Eigen::VectorXd>& obs,
                               const Eigen::Ref<const Eigen::VectorXd>& action_gradient);
  // t of λ_t for clock = kCaller, in [0, perturbation.t_max] (InvalidArgument "mnemo.progress").
  void SetProgress(double t);

  void Apply(const Eigen::Ref<const Eigen::MatrixXf>& states,
             const Eigen::Ref<const Eigen::MatrixXf>& actions,
             Eigen::Ref<Eigen::MatrixXf> grads,
             CriticProbe& critic,
             std::int64_t actor_update_index) override;

  const MnemoGStats& last_stats() const { return stats_; }
  const MnemoGOptions& options() const { return options_; }
  const batched::GradientMemory& memory() const { return memory_; }
  // ∇^all_{t−1} of eq. 9, d_a × 1: the minibatch mean of the last Apply's fused directions (zero
  // before the first Apply); read by kRecursive only.
  const Eigen::MatrixXf& running_fused() const { return running_all_; }
  // The last Apply's per-column intermediates (valid until the next Apply): ∇^hist, β, ∇^all,
  // a_pert (kPerturbedCritic / kTargetRegression only) and h.
  const Eigen::MatrixXf& last_grad_hist() const { return hist_; }
  const Eigen::VectorXf& last_beta() const { return beta_; }
  const Eigen::MatrixXf& last_fused() const { return fused_; }
  const Eigen::MatrixXf& last_perturbed() const { return perturbed_; }
  const Eigen::MatrixXf& last_direction() const { return h_; }

  // Bit-exact resume (record_tag "MNEMO-MG" v1, then agents/nn's binary fields): the sizes and the
  // options that shape the state (checked on Load: InvalidArgument naming the field), the memory
  // (slots, FIFO head, push count, its Rng), ∇^all_{t−1}, the progress t, the pending environment
  // state / pair and the last stats. Load changes nothing on error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void EnsureBatch(Eigen::Index b);
  double ProgressFor(std::int64_t actor_update_index) const;

  MnemoGOptions options_;
  int obs_dim_, action_dim_;
  batched::GradientMemory memory_;
  batched::RetrievalWorkspace retrieval_ws_;
  batched::BatchRetrieval retrieval_;
  Eigen::MatrixXf running_all_;   // ∇^all_{t−1}, d_a × 1
  Eigen::MatrixXf env_query_;     // s_t, d_s × 1
  Eigen::MatrixXf env_gradient_;  // ∇_a Q(s_t, μ(s_t)), d_a × 1
  bool has_env_state_ = false;
  bool has_env_gradient_ = false;  // a pair waiting to be stored
  double progress_ = 0.0;
  // Per-column workspaces, d_a × B (beta_: B; q_: 1 × B).
  Eigen::MatrixXf grad_in_, hist_, fused_, perturbed_, critic_grad_, h_, q_;
  Eigen::VectorXf beta_;
  MnemoGStats stats_;
};

const char* ToString(MnemoStates states);
// "minibatch" or "environment".
MnemoStates ParseMnemoStates(std::string_view name, std::string_view field = "states");
const char* ToString(MnemoClock clock);
// "caller" or "actor_updates".
MnemoClock ParseMnemoClock(std::string_view name, std::string_view field = "clock");

}  // namespace mnemo::agents
