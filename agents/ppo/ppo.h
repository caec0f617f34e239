// PPO with the clipped surrogate (Schulman et al. 2017, "Proximal Policy Optimization
// Algorithms", eq. 7 and 9), as CleanRL's ppo_continuous_action.py (diagonal Gaussian) and ppo.py
// (categorical) run it (vwxyzjn/cleanrl@fe8d8a03); the paper's Alg. 3 without the memory
// (Mnemo-π plugs in through PolicyAnchor, policy_anchor.h).
//
// Networks: a separate actor (the policy's Mlp: the Gaussian mean, or the logits) and critic V_φ
// (an Mlp with one linear output), each an MLP on the observation or, with network =
// kMinAtarConv, each with its own copy of the MinAtar torso's conv input stage (PpoNetwork),
// orthogonal init with CleanRL's gains (√2 hidden, 0.01 actor output, 1.0 critic output, biases 0),
// drawn critic first, then actor (CleanRL's Agent.__init__ order); the Gaussian's state-independent
// log-std ℓ starts at log(initial_std).
//
// One Update on a full rollout buffer of T × N steps (batch TN, minibatch M = TN /
// num_minibatches):
//   advantages and returns by GAE(γ, λ) with truncation bootstrapping (gae.h)
//   for epoch = 1 … update_epochs:
//     indices ← a fresh permutation (RolloutBuffer::Shuffle, from `rng`)
//     for each minibatch of M indices:
//       log π_θ(a|s), H, V_φ(s) at the minibatch                           (current θ, φ)
//       [anchor: ℓ_i replacing log π_θold, and/or a penalty P]            (policy_anchor.h)
//       ρ_i = exp(log π_θ(a_i|s_i) − ℓ_i),  ℓ_i = log π_θold(a_i|s_i) without an anchor
//       approx_kl = mean((ρ − 1) − log ρ), clipfrac = mean[|ρ − 1| > ε]     (CleanRL's)
//       Â = (A − mean A) / (std A + 1e-8) over the minibatch (std with n − 1)   if norm_adv
//       L_pg = mean max(−Â ρ, −Â clip(ρ, 1 − ε, 1 + ε))
//       L_v  = ½ mean max((V − R)², (V_old + clip(V − V_old, −ε, ε) − R)²)   if clip_vloss
//            = ½ mean (V − R)²                                               otherwise
//       L = L_pg − c_ent mean H + c_v L_v (+ P)
//       g = ∇_{θ, ℓ, φ} L; one global clip of ‖g‖ (actor, ℓ and critic together) to
//           max_grad_norm (torch's clip_grad_norm_); one Adam step on every parameter
//     if target_kl is set and the last minibatch's approx_kl > target_kl: stop (CleanRL checks
//     after the whole epoch)
// Gradients of the max at a tie go half to each side and clip passes the gradient on its closed
// interval, as torch's autograd does (so the numbers are torch's, not a sub-gradient choice).
// CleanRL uses ONE Adam over all parameters; Adam is element-wise with one step count, so the
// three Adams here (actor, ℓ, critic) at one learning rate compute the same numbers.
//
// Learning-rate annealing is the caller's: CleanRL sets lr = (1 − (k − 1)/K) · lr₀ before update
// k = 1 … K of K = total_timesteps / (T N) updates (AnnealedLearningRate below); call
// set_learning_rate with it before each Update when options().anneal_lr.
//
// Allocation: workspaces are sized at construction for the minibatch size and for N acting
// columns; Update, Sample, Value and Act do not touch the heap (other batch sizes re-size the
// networks' workspaces once). Randomness: only through the Rng the caller passes (sampling: one
// normal per action dimension per column, or one uniform per column; Update: one permutation of
// TN per epoch).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "agents/nn/adam.h"
#include "agents/nn/mlp.h"
#include "agents/ppo/categorical_policy.h"
#include "agents/ppo/diag_gaussian_policy.h"
#include "agents/ppo/policy_anchor.h"
#include "agents/ppo/rollout_buffer.h"
#include "core/rng.h"

namespace mnemo::agents {

// The torso of the actor and of the critic (each network has its own).
enum class PpoNetwork {
  kMlp,  // the hidden layers straight on the flat observation
  // MinAtar (Young & Tian 2019; shared/specs/minatar.md §8.1): the observation read as a 10×10×C
  // grid in envs/minatar's (row, col, channel) order (docs/minatar.md), one 3×3 conv with 16
  // filters, stride 1, no padding → 16×8×8 = 1024 features → the activation → the hidden layers
  // (the paper: {128}). C = obs_dim / 100; an obs_dim that is not a multiple of 100 is refused.
  kMinAtarConv,
};
std::string_view PpoNetworkName(PpoNetwork n);  // "mlp", "minatar_conv"
// Inverse; InvalidArgument("<field>: unknown network, expected mlp or minatar_conv (got <name>)").
PpoNetwork ParsePpoNetwork(std::string_view name, std::string_view field);
// The MinAtar torso's conv on a 10×10×(obs_dim/100) grid; InvalidArgument naming `field` and
// obs_dim unless obs_dim is a positive multiple of 100.
nn::Conv2dShape MinAtarConvShape(int obs_dim, std::string_view field);

struct PPOOptions {
  // Rollout shape (read by the loop and by the buffer's size checks): CleanRL continuous 1 × 2048.
  int num_envs = 1;
  int num_steps = 2048;
  double gamma = 0.99;         // γ ∈ [0, 1]
  double gae_lambda = 0.95;    // λ ∈ [0, 1]
  int update_epochs = 10;      // >= 1
  int num_minibatches = 32;    // >= 1, must divide num_envs · num_steps (M = TN / this)
  double clip_coef = 0.2;      // ε > 0 (also the value clip's range, as CleanRL)
  bool clip_vloss = true;      // clipped value loss
  double vf_coef = 0.5;        // c_v >= 0
  double ent_coef = 0.0;       // c_ent >= 0
  double max_grad_norm = 0.5;  // global clip; 0 = no clipping (RLtools), else > 0
  // Adam over all parameters: lr 3e-4, torch's β, ε 1e-5 (CleanRL `eps=1e-5`).
  nn::AdamOptions optimizer = {3e-4, 0.9, 0.999, 1e-5};
  bool anneal_lr = true;            // read by the caller (see the top)
  std::optional<double> target_kl;  // > 0 when set; none in CleanRL
  bool norm_adv = true;             // per-minibatch advantage normalisation
  // Networks: CleanRL 64-64 tanh for both, separate, MLP torso.
  PpoNetwork network = PpoNetwork::kMlp;
  std::vector<int> actor_hidden = {64, 64};
  std::vector<int> critic_hidden = {64, 64};
  nn::Activation activation = nn::Activation::kTanh;
  nn::OutputHead mean_head = nn::OutputHead::kIdentity;  // Gaussian mean's head
  double initial_std = 1.0;                 // Gaussian σ at start, > 0 (CleanRL: log-std 0)
  double hidden_gain = 1.4142135623730951;  // √2, orthogonal init of hidden layers, >= 0
  double actor_output_gain = 0.01;          // >= 0
  double critic_output_gain = 1.0;          // >= 0
  // Training-loop setting (not read by Update): CleanRL 1M steps; K = total / (T N) updates.
  std::int64_t total_timesteps = 1'000'000;

  // CleanRL ppo_continuous_action.py's Args: every default above.
  static PPOOptions CleanRLContinuous();
  // CleanRL ppo.py's Args (CartPole-v1): 4 envs × 128 steps, 4 minibatches, 4 epochs, lr 2.5e-4
  // annealed, ε 0.2, clip_vloss, c_v 0.5, c_ent 0.01, max_grad_norm 0.5, 64-64 tanh, 500k steps.
  static PPOOptions CleanRLDiscrete();
  // XuanCe's PPO MuJoCo config, which the paper (§5) used (../shared/anchors/rl-benchmarks.md §5;
  // agi-brain/xuance configs/ppo/mujoco.yaml): 16 envs × 256 steps, 8 minibatches, 16 epochs, lr
  // 4e-4 (no decay key), γ 0.99, λ 0.95, ε 0.2, c_v 0.25, c_ent 0, grad clip 0.5, advantage
  // normalisation, leaky_relu, tanh on the mean. Deviations: XuanCe shares a 256 representation
  // layer before 256-wide actor and critic heads; here actor and critic are separate 256-256. The
  // config has no value-clip key: clip_vloss off (plain ½ MSE). Observation and reward
  // normalisation (range 5) are env wrappers, the loop's.
  static PPOOptions PaperDefaults();
  // RLtools' Pendulum PPO (rl-tools@9acdf5c, src/rl/environments/pendulum/ppo/cpu/; §4c of the
  // anchors): 4 envs × 1024 steps, 75 updates (307,200 steps), minibatch 256 (16 minibatches), 2
  // epochs, Adam lr 1e-3 constant with ε 1e-8, no gradient clipping, actor and critic 64-64 ReLU,
  // initial std 2.0, γ 0.9, λ 0.95, ε 0.2, no value clipping, c_ent 0, value loss ½ MSE (c_v 1
  // with CleanRL's ½), advantages normalised per minibatch. Deviations: RLtools zeroes the TD
  // error at a truncation, this bootstraps it (gae.h); RLtools has separate actor and critic
  // Adams, which computes the same numbers without a global clip; init is orthogonal here.
  static PPOOptions RLtoolsPendulum();
  // gymnax-blines' MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/*-MinAtar/ppo.yaml;
  // shared/specs/minatar.md §8.3): 128-step rollouts, 8 minibatches, 4 epochs, clip 0.2, λ 0.95,
  // γ 0.999, lr 5e-4, c_ent 0.01, c_v 0.5, grad clip 0.5, 10M steps. Deviations: the MinAtar
  // paper's conv torso (kMinAtarConv, hidden {128}, ReLU) instead of blines' 2×256 MLP; 8 envs,
  // not 64 (one core: the same 8-minibatch split of a 1024-step batch gives an update every 1,024
  // steps instead of 8,192, so a short run gets 8× more updates; minibatch 128); the learning
  // rate is constant without blines' 5% warm-up (no warm-up schedule here); value clipping and
  // Adam ε 1e-5 are CleanRL's (the spec does not record blines' value-loss form).
  static PPOOptions GymnaxMinAtar();

  int batch_size() const { return num_envs * num_steps; }                // TN
  int minibatch_size() const { return batch_size() / num_minibatches; }  // M
  // Throws InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "ppo") const;
};

// CleanRL's linear schedule: lr₀ · (1 − (iteration − 1)/num_iterations), iteration = 1 … K.
double AnnealedLearningRate(double base_lr, std::int64_t iteration, std::int64_t num_iterations);

// What one minibatch's loss was (before its step).
struct PPOMinibatchLoss {
  double loss = 0.0;           // L (including the anchor's penalty)
  double policy_loss = 0.0;    // L_pg
  double value_loss = 0.0;     // L_v
  double entropy = 0.0;        // mean H
  double approx_kl = 0.0;      // mean((ρ − 1) − log ρ)
  double old_approx_kl = 0.0;  // mean(−log ρ)
  double clipfrac = 0.0;       // mean[|ρ − 1| > ε]
  double penalty = 0.0;        // P, 0 without an active anchor penalty
  double grad_norm = 0.0;      // ‖g‖ before clipping (MinibatchStep only)
};

// What one Update did (CleanRL's logged values: the LAST minibatch's losses, clipfrac averaged
// over every minibatch run).
struct PPOUpdateStats {
  std::int64_t update = 0;  // this update's 1-based count
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy = 0.0;
  double approx_kl = 0.0;
  double old_approx_kl = 0.0;
  double clipfrac = 0.0;
  double penalty = 0.0;
  double explained_variance = 0.0;  // 1 − Var(R − V)/Var(R) over the batch; NaN if Var(R) = 0
  double grad_norm = 0.0;           // ‖g‖ of the last minibatch, before clipping
  double learning_rate = 0.0;
  int epochs = 0;       // epochs run (fewer than update_epochs after a target-KL stop)
  int minibatches = 0;  // minibatch steps taken
  bool early_stopped = false;
};

class PPO {
 public:
  // action_dim: the Gaussian's action dimension, or the number of discrete actions (>= 2).
  // Validates (InvalidArgument "ppo.<field>") and initialises from init_rng (see the top).
  PPO(int obs_dim, int action_dim, PolicyKind kind, PPOOptions options, Rng& init_rng);

  const PPOOptions& options() const { return options_; }
  PolicyKind kind() const { return kind_; }
  int obs_dim() const { return obs_dim_; }
  // Rows of an action column: the Gaussian's dimension, 1 for categorical (the index).
  int action_rows() const { return kind_ == PolicyKind::kDiagGaussian ? action_dim_ : 1; }
  // The Gaussian's dimension or the number of discrete actions.
  int action_dim() const { return action_dim_; }
  std::int64_t num_updates() const { return num_updates_; }

  // The actor network (the Gaussian mean's, or the logits'), the critic and ℓ (empty for
  // categorical), with their gradients.
  nn::Mlp& actor();
  const nn::Mlp& actor() const;
  nn::Mlp& critic() { return critic_; }
  const nn::Mlp& critic() const { return critic_; }
  Eigen::VectorXf& log_std();
  const Eigen::VectorXf& log_std() const;
  Eigen::VectorXf& log_std_grad();
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& log_std_optimizer() const { return log_std_adam_; }
  const nn::Adam& critic_optimizer() const { return critic_adam_; }
  double learning_rate() const { return actor_adam_.options().learning_rate; }
  // Sets every Adam's lr (> 0 finite; InvalidArgument "adam.learning_rate").
  void set_learning_rate(double lr);
  // A buffer of this agent's rollout shape.
  RolloutBuffer MakeRolloutBuffer() const;

  // Deterministic action: the Gaussian mean (unclipped), or the argmax index (as a double).
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action);
  // For obs (obs_dim × B): sampled actions (action_rows × B), their log-probs and V(s) (1 × B).
  void Sample(const Eigen::Ref<const Eigen::MatrixXf>& obs,
              Rng& rng,
              Eigen::Ref<Eigen::MatrixXf> actions,
              Eigen::Ref<Eigen::MatrixXf> log_probs,
              Eigen::Ref<Eigen::MatrixXf> values);
  // V(s) for obs (obs_dim × B) into values (1 × B) (also for truncated final observations).
  void Value(const Eigen::Ref<const Eigen::MatrixXf>& obs, Eigen::Ref<Eigen::MatrixXf> values);
  // log π_θ(a|s) for obs and actions (action_rows × B) into log_probs (1 × B).
  void LogProb(const Eigen::Ref<const Eigen::MatrixXf>& obs,
               const Eigen::Ref<const Eigen::MatrixXf>& actions,
               Eigen::Ref<Eigen::MatrixXf> log_probs);

  // One PPO update (see the top): computes the buffer's advantages and returns, then runs the
  // epochs. The buffer must have this agent's shape (InvalidArgument "ppo.buffer.<field>").
  PPOUpdateStats Update(RolloutBuffer& buffer, Rng& rng, PolicyAnchor* anchor = nullptr);

  // The loss of one minibatch (buffer columns `indices`, advantages already computed) and its
  // gradient into actor().grads(), log_std_grad() and critic().grads(), overwritten; no clip, no
  // step. Update's inner step, exposed for tests and tools. indices.size() <= minibatch_size()
  // does not allocate; a larger one re-sizes the workspaces.
  PPOMinibatchLoss ComputeMinibatchGradient(const RolloutBuffer& buffer,
                                            std::span<const int> indices,
                                            PolicyAnchor* anchor = nullptr,
                                            int epoch = 0,
                                            int minibatch = 0);

  // One minibatch step of Update: ComputeMinibatchGradient, the global gradient-norm clip and
  // the Adam steps. Update is buffer.ComputeAdvantages, then per epoch buffer.Shuffle(rng) and
  // MinibatchStep on each slice of indices(), then the target-KL check; a loop that resumes
  // inside an update can run these pieces itself (it then keeps its own update count).
  PPOMinibatchLoss MinibatchStep(const RolloutBuffer& buffer,
                                 std::span<const int> indices,
                                 PolicyAnchor* anchor = nullptr,
                                 int epoch = 0,
                                 int minibatch = 0);

  // The whole learning state, bit-exact: the update count, actor, ℓ, critic and the three Adams
  // (record tag "MNEMO-PO" v1, then agents/nn records). Load checks the policy kind and every
  // architecture and size (InvalidArgument naming the field) and changes nothing on error. The
  // Rng and the rollout buffer are the caller's (Rng::Save, RolloutBuffer::Save).
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void EnsureMinibatch(Eigen::Index m);
  void RequireObs(const Eigen::Ref<const Eigen::MatrixXf>& obs, const char* field) const;
  // log π(actions|·) at the actor's last Forward into log_probs (categorical: from
  // act_log_softmax_, which the caller filled from that Forward).
  void ActingLogProb(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                     Eigen::Ref<Eigen::MatrixXf> log_probs);

  PPOOptions options_;
  PolicyKind kind_;
  int obs_dim_;
  int action_dim_;
  std::optional<DiagGaussianPolicy> gaussian_;
  std::optional<CategoricalPolicy> categorical_;
  nn::Mlp critic_;
  nn::Adam actor_adam_, log_std_adam_, critic_adam_;
  Eigen::VectorXf no_log_std_;  // the empty ℓ of a categorical policy
  std::int64_t num_updates_ = 0;

  // Minibatch workspaces (M columns).
  Eigen::MatrixXf mb_obs_, mb_actions_, mb_old_logp_, mb_adv_, mb_returns_, mb_values_;
  Eigen::MatrixXf new_logp_, entropy_, ratio_logp_, dlogp_, dentropy_, dvalue_;
  Eigen::MatrixXf dist_grad_;            // ∂L/∂μ (act × M) or ∂L/∂z (n × M)
  Eigen::MatrixXf anchor_grad_;          // the anchor's ∂P/∂μ or ∂P/∂z
  Eigen::MatrixXf anchor_log_std_grad_;  // the anchor's ∂P/∂ℓ (act × 1)
  Eigen::MatrixXf mb_log_softmax_;       // categorical ls (n × M)
  // Acting workspaces.
  Eigen::MatrixXf act_log_softmax_;  // categorical ls (n × B acting columns)
  Eigen::MatrixXf obs_one_;          // obs_dim × 1
};

}  // namespace mnemo::agents
