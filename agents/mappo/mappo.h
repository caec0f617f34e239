// MAPPO, the MLP variant (`mappo`) and the recurrent one (`rmappo`: "Recurrent" below), as the
// authors' code runs it on MPE Spread
// (marlbenchmark/on-policy @ de66d7a; specs/mpe-mappo.md Part B): PPO with one actor shared by the
// N agents (parameter sharing, no agent id) on each agent's own observation and one centralised
// critic on the team's state share_obs = [o_0, …, o_{N−1}] (IPPO: the agent's own observation),
// value targets normalised by ValueNorm (value_norm.h). The paper (§5, "we directly apply the
// overall Mnemo framework to MAPPO") adds Mnemo-π through the same PolicyAnchor seam as PPO
// (agents/ppo/policy_anchor.h); the loop and its files are agents/train/mappo_trainer.h.
//
// Rollout buffer (MappoBuffer): T = episode_length steps × E = n_rollout_threads envs × N agents;
// a step's E·N columns are ordered (env, agent), column e·N + i, so the whole buffer is flat in
// (time, env, agent) order, index t·E·N + e·N + i: the MLP variant's order (§B7). Slots t = 0 … T
// of obs, share_obs, values and masks; t = 0 … T − 1 of actions, log-probs and rewards.
//
// One Update (MAPPO::Update), per iteration:
//   returns (§B4), with dn = ValueNorm's de-normalise at its current statistics, V[T] the value of
//   the last observations, mask[t+1] = 0 where the episode ended on step t:
//     δ_t = r_t + γ dn(V_{t+1}) mask_{t+1} − dn(V_t),  gae ← δ_t + γ λ mask_{t+1} gae,
//     ret_t = gae + dn(V_t)                                  (raw reward units; t = T−1 … 0)
//   advantages (§B6): A = ret − dn(V), standardised over the whole buffer,
//     A ← (A − mean A)/(std A + 1e-5) (population std)
//   for epoch = 1 … ppo_epoch: a fresh permutation of the T·E·N rows split into num_mini_batch
//   mini-batches (§B7, MLP order); per mini-batch (§B8), from ONE forward pass of both networks:
//     1. actor: ρ = exp(log π_θ(a|o) − ℓ), ℓ = log π_θold(a|o) (or the anchor's, policy_anchor.h);
//        L_π = −mean min(ρ A, clip(ρ, 1 − ε, 1 + ε) A); minimise L_π − c_ent mean H (+ the
//        anchor's penalty); clip ‖∇θ‖ to max_grad_norm (torch: × max/(‖g‖ + 1e-6)); Adam step
//     2. ValueNorm.update(the mini-batch's returns); y = normalise(ret)
//     3. critic: V_clip = V_old + clip(V − V_old, −ε, ε) (normalised units);
//        L_V = mean max(h(y − V), h(y − V_clip)), h the Huber loss with δ (h(e) = e²/2 for |e| ≤ δ,
//        δ(|e| − δ/2) beyond; or e² without use_huber_loss, and h(y − V) alone without the clip);
//        minimise c_v L_V; clip the critic's ‖∇φ‖ to max_grad_norm; Adam step
//   So an iteration takes ppo_epoch·num_mini_batch actor steps, as many critic steps and as many
//   ValueNorm updates (Spread: 10 each, §B12). Gradients at ties of min / max go half to each side
//   and clip passes its gradient on the closed interval, as torch's autograd.
//
// Recurrent (options.recurrent, rmappo; §B2, §B3, §B7): the buffer also stores, per slot
// t = 0 … T, the actor's and the critic's GRU state BEFORE step t (actor_hidden(t),
// critic_hidden(t), H × E·N, the raw state, not yet multiplied by mask[t]). The rollout acts with
// T = 1 steps from (hidden(t), mask[t]) and writes the new state into slot t + 1; where an episode
// ended on step t the trainer zeroes slot t + 1's columns (and mask[t+1] = 0 resets it again).
// AfterUpdate copies slot T to slot 0, the hidden states too. The update cuts the rollout into
// chunks of L = data_chunk_length steps in (thread, agent, time) order (chunks.h): per epoch a
// fresh permutation of the E·N·T / L chunks split into num_mini_batch groups of K; each chunk's
// actor and critic run L GRU steps from the hidden state stored at the chunk's first step, with
// the stored masks; the losses are those above, means over the K·L samples, with BPTT through the
// L steps (not into the stored initial states). With an anchor (Mnemo-π), its indices are the
// rollout columns of the K·L samples (chunk-major, column s·K + k = step s of chunk k), so the
// anchor reads its per-rollout quantities at the very samples; RolloutLogits gives it the old
// policy's logits at every stored (obs, hidden, mask).
//
// Allocation: the constructor sizes every workspace for the mini-batch and the acting batch E·N
// and runs both networks once at each; Update, Act and Values do not allocate afterwards (with an
// anchor that does not allocate). Randomness: only from the Rng the caller passes (one uniform per
// sampled action; one permutation per epoch, Fisher–Yates with Rng::Below).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "agents/mappo/chunks.h"
#include "agents/mappo/networks.h"
#include "agents/mappo/value_norm.h"
#include "agents/nn/adam.h"
#include "agents/ppo/policy_anchor.h"
#include "core/rng.h"

namespace mnemo::agents {

struct MAPPOOptions {
  // Every default is Spread()'s (B10 of the spec; the config.py default, where the Spread script
  // overrides it, in brackets).
  int n_rollout_threads = 128;   // E >= 1 (config 32)
  int episode_length = 25;       // T >= 1, the rollout length (config 200)
  int ppo_epoch = 10;            // >= 1 (config 15)
  int num_mini_batch = 1;        // >= 1, divides T·E·N
  double clip_param = 0.2;       // ε > 0: the policy's and the value's clip
  double entropy_coef = 0.01;    // c_ent >= 0
  double value_loss_coef = 1.0;  // c_v >= 0
  double max_grad_norm = 10.0;   // > 0, actor and critic separately; 0 = no clipping
  double gamma = 0.99;           // γ ∈ [0, 1]
  double gae_lambda = 0.95;      // λ ∈ [0, 1]
  bool use_huber_loss = true;
  double huber_delta = 10.0;  // δ > 0
  bool use_clipped_value_loss = true;
  bool use_valuenorm = true;  // off: the critic predicts raw returns (dn = identity)
  ValueNormOptions value_norm;
  // Separate Adams, torch's β, ε 1e-5, weight decay 0; lr 7e-4 each (config 5e-4).
  nn::AdamOptions actor_optimizer = {7e-4, 0.9, 0.999, 1e-5};
  nn::AdamOptions critic_optimizer = {7e-4, 0.9, 0.999, 1e-5};
  // Networks (networks.h): hidden_size 64, layer_N 1, Tanh (the script's --use_ReLU is a
  // store-false flag: B2, B11), the input LayerNorm on, orthogonal init, hidden gain from the
  // activation, actor head gain 0.01 (--gain), critic head gain 1.
  int hidden_size = 64;
  int layer_n = 1;  // >= 0 extra hidden blocks (layer_N): 1 + layer_n hidden layers
  nn::Activation activation = nn::Activation::kTanh;
  bool use_feature_normalization = true;
  double actor_output_gain = 0.01;
  double critic_output_gain = 1.0;
  bool use_centralized_v = true;  // the critic on share_obs; false: on the agent's obs (IPPO)
  // The recurrent variant (B1 `rmappo`, the Spread script's default): GRU actor and critic
  // (networks.h), hidden states carried through the rollout, mini-batches of chunks of
  // data_chunk_length steps (chunks.h, B7; see "Recurrent" at the top). Off by default here:
  // Spread() is the MLP variant (`mappo`); the `rmappo` preset (presets/mappo.yaml) turns it on.
  bool recurrent = false;
  int data_chunk_length = 10;  // L >= 1, divides T·E·N (ValidateBatching)

  // The authors' Spread script train_mpe_spread.sh at OP HEAD, MLP variant (B1 `mappo`): the
  // member defaults above. Deviations recorded (B11 choices): Tanh (the script's flags), MLP
  // instead of the script's default rmappo (recurrent = true: the `rmappo` preset), ValueNorm
  // (HEAD, not Pop-Art); Huber as the spec's h(e) (symmetric; the code's huber_loss masks e < −δ, a
  // case normalised targets do not reach).
  static MAPPOOptions Spread();
  // onpolicy/config.py's own defaults (no script flags): 32 threads × 200 steps, ppo_epoch 15,
  // lr 5e-4 for both, ReLU (use_ReLU's default); the rest as Spread().
  static MAPPOOptions ConfigDefaults();

  int batch_size(int num_agents) const { return episode_length * n_rollout_threads * num_agents; }
  // The recurrent variant's chunks of data_chunk_length steps for N agents (B7).
  ChunkLayout chunk_layout(int num_agents) const {
    return ChunkLayout{n_rollout_threads, num_agents, episode_length, data_chunk_length};
  }
  // InvalidArgument("<field>.<member>: … (got …)"); what depends on N is ValidateBatching's.
  void Validate(std::string_view field = "mappo") const;
  // The mini-batches against the batch of N agents: the MLP's num_mini_batch divides T·E·N;
  // rmappo's data_chunk_length divides it and num_mini_batch is at most the chunk count.
  // InvalidArgument naming the field. MAPPO's constructor and TrainConfig::Validate call it.
  void ValidateBatching(int num_agents, std::string_view field = "mappo") const;
};

// The rollout (see the top): column-major matrices, one column per (t, e, i).
class MappoBuffer {
 public:
  // hidden_dim > 0 adds the recurrent variant's hidden-state arrays (zero at the start).
  MappoBuffer(int episode_length,
              int num_envs,
              int num_agents,
              int obs_dim,
              int share_obs_dim,
              int hidden_dim = 0);
  int num_steps() const { return t_; }
  int num_envs() const { return e_; }
  int num_agents() const { return n_; }
  int columns_per_step() const { return e_ * n_; }
  int size() const { return t_ * e_ * n_; }  // T·E·N samples

  // Slot t's E·N columns (t = 0 … T for obs, share_obs, values, masks; 0 … T − 1 for the rest).
  nn::MatrixMap obs(int t) { return Slot(obs_, t); }
  nn::MatrixMap share_obs(int t) { return Slot(share_obs_, t); }
  nn::MatrixMap values(int t) { return Slot(values_, t); }
  nn::MatrixMap masks(int t) { return Slot(masks_, t); }
  nn::MatrixMap actions(int t) { return Slot(actions_, t); }
  nn::MatrixMap log_probs(int t) { return Slot(log_probs_, t); }
  nn::MatrixMap rewards(int t) { return Slot(rewards_, t); }
  // Recurrent only (hidden_dim > 0): the GRU states before step t, H × E·N (see MAPPO's top).
  nn::MatrixMap actor_hidden(int t) { return Slot(actor_hidden_, t); }
  nn::MatrixMap critic_hidden(int t) { return Slot(critic_hidden_, t); }
  const Eigen::MatrixXf& actor_hidden() const { return actor_hidden_; }
  const Eigen::MatrixXf& critic_hidden() const { return critic_hidden_; }
  int hidden_dim() const { return static_cast<int>(actor_hidden_.rows()); }
  // Whole arrays ((T + 1)·E·N or T·E·N columns).
  const Eigen::MatrixXf& obs() const { return obs_; }
  const Eigen::MatrixXf& share_obs() const { return share_obs_; }
  const Eigen::MatrixXf& values() const { return values_; }
  const Eigen::MatrixXf& masks() const { return masks_; }
  const Eigen::MatrixXf& actions() const { return actions_; }
  const Eigen::MatrixXf& log_probs() const { return log_probs_; }
  const Eigen::MatrixXf& rewards() const { return rewards_; }
  const Eigen::MatrixXf& returns() const { return returns_; }
  const Eigen::MatrixXf& advantages() const { return advantages_; }
  Eigen::MatrixXf& mutable_returns() { return returns_; }
  Eigen::MatrixXf& mutable_advantages() { return advantages_; }
  // The first T·E·N columns of obs (the rollout's observations; Mnemo-π's states).
  nn::ConstMatrixMap rollout_obs() const { return {obs_.data(), obs_.rows(), size()}; }

  // After the update (§B3): slot T of obs, share_obs and masks (and the hidden states) is copied
  // to slot 0.
  void AfterUpdate();

 private:
  nn::MatrixMap Slot(Eigen::MatrixXf& m, int t) {
    const Eigen::Index step = Eigen::Index{e_} * n_;
    return {m.data() + m.rows() * step * t, m.rows(), step};
  }
  int t_, e_, n_;
  Eigen::MatrixXf obs_, share_obs_, values_, masks_, actions_, log_probs_, rewards_, returns_,
      advantages_, actor_hidden_, critic_hidden_;
};

struct MappoUpdateStats {
  std::int64_t update = 0;  // this update's 1-based count
  // Means over the update's mini-batch steps (the authors' train_info averages).
  double policy_loss = 0.0;       // L_π
  double value_loss = 0.0;        // L_V (normalised units)
  double entropy = 0.0;           // mean H of the current policy
  double ratio = 0.0;             // mean ρ
  double actor_grad_norm = 0.0;   // ‖∇θ‖ before clipping
  double critic_grad_norm = 0.0;  // ‖∇φ‖ before clipping
  double penalty = 0.0;           // the anchor's P (0 without one)
  double clipfrac = 0.0;          // mean [|ρ − 1| > ε]
  int actor_steps = 0, critic_steps = 0, value_norm_updates = 0;
  double advantage_mean = 0.0, advantage_std = 0.0;  // before standardising
};

class MAPPO {
 public:
  // obs_dim: an agent's observation; share_obs_dim: the centralised state (read when
  // use_centralized_v); num_actions >= 2 (Discrete); num_agents >= 1. Validates (InvalidArgument
  // "mappo.<field>", e.g. a num_mini_batch that does not divide T·E·N; recurrent: a
  // data_chunk_length that does not divide T·E·N, more mini-batches than chunks) and initialises
  // from init_rng: the actor's layers, then the critic's (rMAPPOPolicy's construction order).
  MAPPO(int obs_dim,
        int share_obs_dim,
        int num_actions,
        int num_agents,
        MAPPOOptions options,
        Rng& init_rng);

  const MAPPOOptions& options() const { return options_; }
  int obs_dim() const { return obs_dim_; }
  int critic_input_dim() const { return critic_.input_dim(); }
  int num_actions() const { return num_actions_; }
  int num_agents() const { return num_agents_; }
  int batch_size() const { return batch_; }
  int minibatch_size() const { return minibatch_; }
  std::int64_t num_updates() const { return num_updates_; }
  MappoNet& actor() { return actor_; }
  const MappoNet& actor() const { return actor_; }
  MappoNet& critic() { return critic_; }
  const MappoNet& critic() const { return critic_; }
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& critic_optimizer() const { return critic_adam_; }
  const ValueNorm& value_norm() const { return value_norm_; }
  ValueNorm& value_norm() { return value_norm_; }
  MappoBuffer MakeBuffer() const;

  // For agent observations (obs_dim × B): sampled action indices (1 × B, as floats) and their
  // log-probs.
  void Act(const Eigen::Ref<const Eigen::MatrixXf>& obs,
           Rng& rng,
           Eigen::Ref<Eigen::MatrixXf> actions,
           Eigen::Ref<Eigen::MatrixXf> log_probs);
  // Recurrent: the same from the GRU states `hidden` (H × B, before the masks) and `masks`
  // (1 × B, 0 at an episode's first step); the new states into next_hidden (H × B; not written
  // when it has 0 columns; may be `hidden` itself). InvalidArgument "mappo.recurrent" for the
  // wrong variant.
  void Act(const Eigen::Ref<const Eigen::MatrixXf>& obs,
           const Eigen::Ref<const Eigen::MatrixXf>& hidden,
           const Eigen::Ref<const Eigen::MatrixXf>& masks,
           Rng& rng,
           Eigen::Ref<Eigen::MatrixXf> actions,
           Eigen::Ref<Eigen::MatrixXf> log_probs,
           Eigen::Ref<Eigen::MatrixXf> next_hidden);
  void ActDeterministic(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                        const Eigen::Ref<const Eigen::MatrixXf>& hidden,
                        const Eigen::Ref<const Eigen::MatrixXf>& masks,
                        Eigen::Ref<Eigen::MatrixXf> actions,
                        Eigen::Ref<Eigen::MatrixXf> next_hidden);
  void Values(const Eigen::Ref<const Eigen::MatrixXf>& critic_input,
              const Eigen::Ref<const Eigen::MatrixXf>& hidden,
              const Eigen::Ref<const Eigen::MatrixXf>& masks,
              Eigen::Ref<Eigen::MatrixXf> values,
              Eigen::Ref<Eigen::MatrixXf> next_hidden);
  // The old policy's logits at every rollout sample (num_actions × T·E·N, time-major): the MLP
  // at rollout_obs(); recurrent, one GRU step from each stored (hidden(t), mask[t]). Valid until
  // the actor's next forward pass.
  nn::ConstMatrixMap RolloutLogits(const MappoBuffer& buffer);
  bool recurrent() const { return options_.recurrent; }
  int hidden_size() const { return options_.hidden_size; }
  // Recurrent: the chunk layout (E·N·T / L chunks) and the chunks per mini-batch K.
  const ChunkLayout& chunk_layout() const { return layout_; }
  int chunks_per_minibatch() const { return chunks_per_minibatch_; }

  // The argmax actions (1 × B), the first maximal logit (evaluation).
  void ActDeterministic(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                        Eigen::Ref<Eigen::MatrixXf> actions);
  // The critic's values (normalised units, 1 × B) for critic inputs (critic_input_dim × B).
  void Values(const Eigen::Ref<const Eigen::MatrixXf>& critic_input,
              Eigen::Ref<Eigen::MatrixXf> values);
  // The actor's logits at obs (num_actions × B), valid until the actor's next forward pass. MLP
  // variant only (recurrent: RolloutLogits, or actor().Forward(x, h0, masks)).
  nn::ConstMatrixMap Logits(const Eigen::Ref<const Eigen::MatrixXf>& obs) {
    return actor_.Forward(obs);
  }
  // What the critic sees at slot t of the buffer: share_obs(t), or obs(t) for IPPO.
  nn::MatrixMap CriticInput(MappoBuffer& buffer, int t) const {
    return options_.use_centralized_v ? buffer.share_obs(t) : buffer.obs(t);
  }

  // §B4 and §B6 into buffer.returns() / advantages(), values[T] already filled (see the top).
  // Returns the advantages' mean and population std before standardising.
  std::pair<double, double> ComputeReturnsAndAdvantages(MappoBuffer& buffer) const;

  // One MAPPO update (see the top). The buffer must have this agent's shape
  // (InvalidArgument "mappo.buffer").
  MappoUpdateStats Update(MappoBuffer& buffer, Rng& rng, PolicyAnchor* anchor = nullptr);

  // What one mini-batch step did (its losses before the steps).
  struct MinibatchResult {
    double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, ratio = 0.0, penalty = 0.0;
    double actor_grad_norm = 0.0, critic_grad_norm = 0.0, clipfrac = 0.0;
  };
  // The losses and gradients of one mini-batch (flat buffer indices, or recurrent: the K chunk
  // indices, targets then 1 × K·L in chunk-major order; advantages computed) into
  // actor().grads() and critic().grads(), overwritten, WITHOUT the ValueNorm update: `y` holds
  // the normalised targets (1 × indices.size()) the caller formed. No clipping, no steps.
  // Update's inner step, exposed for the gradient tests.
  MinibatchResult ComputeMinibatchGradients(const MappoBuffer& buffer,
                                            std::span<const int> indices,
                                            const Eigen::Ref<const Eigen::MatrixXf>& targets,
                                            PolicyAnchor* anchor,
                                            int epoch,
                                            int minibatch);

  // The learning state, bit-exact (record tag "MNEMO-MA" v1): sizes, the update count, both
  // networks, both Adams and ValueNorm. Load checks every size (InvalidArgument naming the field)
  // and changes nothing on error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void Gather(const MappoBuffer& buffer, std::span<const int> indices);
  // Recurrent: the chunk-major samples of `chunks`, their initial states, masks and the rollout
  // columns (into mb_columns_).
  void GatherChunks(const MappoBuffer& buffer, std::span<const int> chunks);
  // Gather (MLP: sample indices) or GatherChunks (recurrent: chunk indices).
  void GatherMinibatch(const MappoBuffer& buffer, std::span<const int> indices);
  // The mini-batch step's samples (what the anchor's indices are).
  std::span<const int> SampleIndices(std::span<const int> indices) const;
  // The actor's part of a mini-batch (gathered) into actor().grads(); the losses into `r`.
  void ActorGradient(std::span<const int> indices,
                     PolicyAnchor* anchor,
                     int epoch,
                     int minibatch,
                     MinibatchResult& r);
  // The critic's part for normalised targets y (1 × M) into critic().grads().
  void CriticGradient(const Eigen::Ref<const Eigen::MatrixXf>& targets, MinibatchResult& r);
  MinibatchResult MinibatchStep(const MappoBuffer& buffer,
                                std::span<const int> indices,
                                PolicyAnchor* anchor,
                                int epoch,
                                int minibatch);

  MAPPOOptions options_;
  int obs_dim_, num_actions_, num_agents_;
  int batch_ = 0, minibatch_ = 0;
  MappoNet actor_, critic_;
  nn::Adam actor_adam_, critic_adam_;
  ValueNorm value_norm_;
  std::int64_t num_updates_ = 0;
  std::vector<int> permutation_;
  ChunkLayout layout_;            // recurrent only
  int chunks_per_minibatch_ = 0;  // K (recurrent)
  std::vector<int> mb_columns_;   // recurrent: the rollout columns of the K·L samples
  Eigen::MatrixXf mb_masks_, mb_actor_h0_, mb_critic_h0_;  // L × K, H × K, H × K
  Eigen::MatrixXf rollout_masks_;                          // 1 × T·E·N (RolloutLogits)
  // Mini-batch workspaces (M columns).
  Eigen::MatrixXf mb_obs_, mb_cin_, mb_actions_, mb_old_logp_, mb_adv_, mb_returns_, mb_values_,
      mb_targets_;
  Eigen::MatrixXf log_softmax_, new_logp_, entropy_, ratio_logp_, dlogp_, dentropy_, dlogits_,
      anchor_grad_, dvalue_;
  Eigen::MatrixXf act_log_softmax_;  // acting (num_actions × E·N)
};

}  // namespace mnemo::agents
