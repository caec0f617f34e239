// DDPG, Deep Deterministic Policy Gradient (Lillicrap et al. 2016, Alg. 1), as CleanRL's
// ddpg_continuous_action.py runs it; the paper's Alg. 2 without the memory (Mnemo-G plugs in
// through ActionGradientTransform, deterministic_actor_critic.h).
//
// One Update on a minibatch {(s_i, a_i, r_i, s'_i, d_i)} of B transitions (d = terminated):
//   y_i  = r_i + γ (1 − d_i) Q_φ'(s'_i, μ_θ'(s'_i))                   (Alg. 2 line 8; no smoothing)
//   L    = (1/B) Σ_i (Q_φ(s_i, a_i) − y_i)²; one Adam step on the critic          (line 9)
//   every policy_frequency-th update (n % policy_frequency == 0, n = 1, 2, …):       (line 10)
//     g_i = ∂Q_φ/∂a at (s_i, μ_θ(s_i)); [optional transform]; Adam step on
//     L_actor = −(1/B) Σ_i Q_φ(s_i, μ_θ(s_i)) (dL/da_i = −g_i / B)              (lines 12–16)
//     θ' ← τ θ + (1 − τ) θ',  φ' ← τ φ + (1 − τ) φ'                                (line 17)
// CleanRL's DDPG also delays the actor (policy_frequency 2: "delayed DDPG", rl-benchmarks.md §1a);
// the original DDPG, and XuanCe's (PaperDefaults), update the actor every step: policy_frequency 1.
// Exploration as TD3: a = clip(μ(s) + N(0, (σ · scale)²), low, high), CleanRL's Gaussian noise
// (not the original paper's Ornstein–Uhlenbeck process).
//
// Allocation and randomness: as TD3 (td3.h). Update draws no random numbers; the Rng argument is
// kept so that DDPG and TD3 take the same calls.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <string_view>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "agents/ddpg/deterministic_actor_critic.h"
#include "agents/nn/adam.h"
#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::agents {

struct DDPGOptions {
  // Networks. CleanRL: actor and critic 256-256 ReLU, PyTorch-default init.
  std::vector<int> actor_hidden = {256, 256};
  std::vector<int> critic_hidden = {256, 256};
  nn::Activation activation = nn::Activation::kRelu;
  // Optimisers. CleanRL: Adam lr 3e-4 (learning_rate) for both, torch's β and ε.
  nn::AdamOptions actor_optimizer = {3e-4, 0.9, 0.999, 1e-8};
  nn::AdamOptions critic_optimizer = {3e-4, 0.9, 0.999, 1e-8};
  double gamma = 0.99;       // discount γ ∈ [0, 1] (CleanRL 0.99)
  double tau = 0.005;        // Polyak τ ∈ [0, 1] (CleanRL 0.005)
  int policy_frequency = 2;  // actor + target updates every n-th update, >= 1 (CleanRL 2)
  // Acting std, × action scale, >= 0: exploration_noise at the start of training, decayed
  // linearly to exploration_noise_final by the loop (ExplorationSigma). CleanRL: 0.1, constant.
  double exploration_noise = 0.1;
  double exploration_noise_final = 0.1;
  // Training-loop settings (read by the loop): CleanRL batch 256, buffer 10⁶, 25,000 warm-up steps.
  int batch_size = 256;
  std::int64_t buffer_size = 1'000'000;
  std::int64_t learning_starts = 25'000;

  // The fields above: CleanRL ddpg_continuous_action.py (vwxyzjn/cleanrl@fe8d8a03, Args).
  static DDPGOptions CleanRLDefaults();
  // XuanCe's DDPG MuJoCo config (agi-brain/xuance@4f0b05b2, configs/ddpg/mujoco.yaml; the paper
  // §5): [400, 300], lr 1e-3 / 1e-3, buffer 200k, batch 100, γ 0.99, τ 0.005, exploration noise
  // 0.5 → 0.1, start_training 10k, actor every step, leaky_relu (torch's slope 0.01).
  static DDPGOptions PaperDefaults();

  // σ at training progress `fraction` ∈ [0, 1]: linear from exploration_noise to
  // exploration_noise_final (clamped outside [0, 1]).
  double ExplorationSigma(double fraction) const;

  // Throws InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "ddpg") const;
};

struct DDPGUpdateStats {
  std::int64_t update = 0;   // n, 1-based
  double qf1_loss = 0.0;     // mean (Q(s, a) − y)², before the step
  double qf1_mean = 0.0;     // mean Q(s, a)
  double target_mean = 0.0;  // mean y
  bool actor_updated = false;
  double actor_loss = 0.0;  // −mean Q(s, μ(s)) before the actor step; 0 unless actor_updated
};

class DDPG {
 public:
  // PyTorch-default init from `init_rng` in CleanRL's order (actor, qf1); targets are copies.
  DDPG(int obs_dim,
       const Eigen::VectorXd& action_low,
       const Eigen::VectorXd& action_high,
       DDPGOptions options,
       Rng& init_rng);

  DDPGUpdateStats Update(const ReplayBatch& batch,
                         Rng& rng,
                         ActionGradientTransform* transform = nullptr);
  double ComputeActorGradient(const Eigen::Ref<const Eigen::MatrixXf>& states,
                              ActionGradientTransform* transform = nullptr);
  double UpdateActor(const Eigen::Ref<const Eigen::MatrixXf>& states,
                     ActionGradientTransform* transform = nullptr);

  // a = μ(s); a = clip(μ(s) + N(0, (σ · scale)²), low, high) with σ = exploration_noise, or the
  // given σ (a schedule's value); uniform warm-up actions.
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action);
  void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
               Rng& rng,
               Eigen::Ref<Eigen::VectorXd> action);
  void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
               double sigma,
               Rng& rng,
               Eigen::Ref<Eigen::VectorXd> action);
  void RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) const;

  const DDPGOptions& options() const { return options_; }
  const ActionBounds& bounds() const { return bounds_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return bounds_.dim(); }
  std::int64_t num_updates() const { return num_updates_; }
  std::int64_t num_actor_updates() const { return num_actor_updates_; }

  nn::Mlp& actor() { return actor_; }
  nn::Mlp& actor_target() { return actor_target_; }
  nn::Mlp& qf1() { return qf1_; }
  nn::Mlp& qf1_target() { return qf1_target_; }
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& qf1_optimizer() const { return qf1_adam_; }

  // The last Update's targets y (1 × B) and target actions μ_θ'(s') (action_dim × B).
  const Eigen::MatrixXf& last_targets() const { return target_q_; }
  Eigen::Ref<const Eigen::MatrixXf> last_target_actions() const {
    return next_in_.bottomRows(action_dim());
  }

  // Counters, four networks, two Adams (record_tag "MNEMO-DD" v1, then agents/nn records);
  // bit-exact, checked, unchanged on error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void EnsureBatch(Eigen::Index b);

  DDPGOptions options_;
  int obs_dim_;
  ActionBounds bounds_;
  nn::Mlp actor_, qf1_, actor_target_, qf1_target_;
  nn::Adam actor_adam_, qf1_adam_;
  std::int64_t num_updates_ = 0;
  std::int64_t num_actor_updates_ = 0;

  Eigen::MatrixXf next_in_;      // [s'; μ'(s')]  (obs + act) × B
  Eigen::MatrixXf target_q_;     // y             1 × B
  Eigen::MatrixXf critic_in_;    // [s; a]        (obs + act) × B
  Eigen::MatrixXf dq_;           // dL/dQ         1 × B
  Eigen::MatrixXf actor_in_;     // [s; μ(s)]     (obs + act) × B
  Eigen::MatrixXf mu_;           // μ(s)          act × B
  Eigen::MatrixXf action_grad_;  // g = ∂Q/∂a     act × B
  Eigen::MatrixXf ones_;         // 1             1 × B
  Eigen::MatrixXf obs_one_;      // acting input  obs × 1
  Eigen::VectorXf act_one_;      // acting output act
};

}  // namespace mnemo::agents
