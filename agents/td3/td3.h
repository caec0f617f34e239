// TD3, Twin Delayed DDPG (Fujimoto, van Hoof & Meger 2018, "Addressing Function Approximation
// Error in Actor-Critic Methods", Alg. 1), as CleanRL's td3_continuous_action.py runs it; the
// paper's Alg. 2 without the memory (Mnemo-G plugs in through ActionGradientTransform).
//
// One Update on a minibatch {(s_i, a_i, r_i, s'_i, d_i)} of B transitions (d = terminated):
//   ε_i   = clip(policy_noise · z_i, −noise_clip, noise_clip) ⊙ scale,  z_i ~ N(0, I)
//           (target-policy smoothing, TD3 paper §5.3; CleanRL multiplies the CLIPPED noise by
//           action_scale = (high − low)/2, so both policy_noise and noise_clip are in units of the
//           half-range: 0.2 and 0.5 are 0.4 and 1.0 in Pendulum's torque units, [−2, 2])
//   a'_i  = clip(μ_θ'(s'_i) + ε_i, low, high)
//   y_i   = r_i + γ (1 − d_i) min(Q_φ1'(s'_i, a'_i), Q_φ2'(s'_i, a'_i))       (clipped double-Q)
//   L_k   = (1/B) Σ_i (Q_φk(s_i, a_i) − y_i)²,  k = 1, 2; one Adam step on each critic
//   every policy_frequency-th update (n % policy_frequency == 0, n = 1, 2, … counting updates):
//     g_i  = ∂Q_φ1/∂a at (s_i, μ_θ(s_i))                                       (paper eq. 8)
//     [optional: g ← transform(s, μ_θ(s), g)]                                (Mnemo-G seam)
//     θ   ← Adam step on L_actor = −(1/B) Σ_i Q_φ1(s_i, μ_θ(s_i)), i.e. dL/da_i = −g_i / B
//     θ' ← τ θ + (1 − τ) θ',  φk' ← τ φk + (1 − τ) φk'                        (Polyak)
// The update count n starts at 1, so the actor first moves on the 2nd update: the same cadence as
// CleanRL's `global_step % policy_frequency == 0` with training from global_step =
// learning_starts + 1 when learning_starts is a multiple of policy_frequency (25,000 and 2).
// CleanRL clamps a' with the FIRST dimension's bounds (low[0], high[0]); this clamps each
// dimension to its own bounds (identical for every task whose bounds are equal across dimensions,
// which includes all of CleanRL's MuJoCo defaults). CleanRL steps both critics with ONE Adam over
// their concatenated parameters; Adam is element-wise with a shared step count, so two Adams
// (one per critic) compute the same numbers.
//
// Threads (TD3Options::threads): with 2, one Update runs on the calling thread and on one
// persistent worker thread that the agent owns (started at construction, idle between updates).
// The twin critics are independent, so each thread takes one: the caller Q1' and Q1's forward,
// backward and Adam step, the worker Q2' and Q2's. The networks both threads need are split by
// samples (Mlp::ForwardColumns, BackwardColumns, ParamGradPart): each thread takes its columns of
// μ_θ'(s') and a', of μ_θ(s), of Q1 at (s, μ(s)) with its input gradient, and of the actor's
// backward pass down to every δ_l, then its rows of every dW_l and its entries of θ for the Adam
// step (Adam::Advance / Apply). The caller alone draws ε (the Rng stays on its thread), forms y,
// the actor loss and dL/da (the transform runs there), and moves θ' and φ1'; the worker moves
// φ2'. The threads meet at a handful of stages (td3.cc). An exception (e.g. from the transform)
// stops both threads where one thread would stop. Every entry of every product is formed by the
// same sum as with one thread (the GEMM's order depends on the inner dimension alone, gemm.h), so
// the result is bit-identical to threads = 1 on every GEMM path (tests/agents/td3_test.cc checks
// every parameter, tests/agents/nn_mlp_test.cc the split passes).
//
// Allocation: every workspace is sized at construction for options.batch_size; Update, Act and
// Explore do not touch the heap (a batch of another size re-sizes the workspaces once).
// Randomness: only through the Rng the caller passes (smoothing noise: B·action_dim normals per
// Update, in column order; exploration: action_dim normals per Explore call).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string_view>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "agents/ddpg/deterministic_actor_critic.h"
#include "agents/nn/adam.h"
#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::agents {

struct TD3Options {
  // Networks. CleanRL: actor and both critics 256-256 ReLU, PyTorch-default init.
  std::vector<int> actor_hidden = {256, 256};
  std::vector<int> critic_hidden = {256, 256};
  nn::Activation activation = nn::Activation::kRelu;
  // Optimisers. CleanRL: Adam lr 3e-4 (learning_rate) for the actor and the critics, torch's
  // β₁ 0.9, β₂ 0.999, ε 1e-8.
  nn::AdamOptions actor_optimizer = {3e-4, 0.9, 0.999, 1e-8};
  nn::AdamOptions critic_optimizer = {3e-4, 0.9, 0.999, 1e-8};
  double gamma = 0.99;             // discount γ ∈ [0, 1] (CleanRL 0.99)
  double tau = 0.005;              // Polyak τ ∈ [0, 1] (CleanRL 0.005)
  double policy_noise = 0.2;       // target smoothing std, × action scale, >= 0 (CleanRL 0.2)
  double noise_clip = 0.5;         // smoothing noise clip, × action scale, >= 0 (CleanRL 0.5)
  int policy_frequency = 2;        // delayed actor + target updates, >= 1 (CleanRL 2)
  double exploration_noise = 0.1;  // acting std, × action scale, >= 0 (CleanRL 0.1)
  // Training-loop settings (read by the loop, not by Update): CleanRL batch_size 256,
  // buffer_size 10⁶, learning_starts 25,000 uniform-random steps before the first update.
  int batch_size = 256;
  std::int64_t buffer_size = 1'000'000;
  std::int64_t learning_starts = 25'000;
  // Threads of one Update: 1 (default) or 2 (the twin critics concurrently and the shared
  // networks split by samples, bit-identical results; see the top of this file). Not a CleanRL
  // setting.
  int threads = 1;

  // The fields above: CleanRL td3_continuous_action.py (vwxyzjn/cleanrl@fe8d8a03, Args).
  static TD3Options CleanRLDefaults();
  // XuanCe's TD3 MuJoCo config (agi-brain/xuance@4f0b05b2, configs/td3/mujoco.yaml), which the
  // paper (§5) says it used: actor and critic [400, 300], lr 1e-3 / 1e-3, buffer 200k, batch 256,
  // γ 0.99, τ 0.005, exploration 0.1, start_training 25k, actor_update_delay 2, leaky_relu
  // (torch's slope 0.01). Deviations: policy_noise / noise_clip are not in that config, so TD3's
  // own 0.2 / 0.5; XuanCe steps 4 parallel envs per iteration (a loop setting).
  static TD3Options PaperDefaults();
  // RLtools' standalone Pendulum TD3 (rl-tools@9acdf5c, src/rl/environments/pendulum/td3/cpu/
  // standalone.cpp; ../shared/anchors/rl-benchmarks.md §4c): 64-64 ReLU, Adam lr 1e-3 with ε 1e-7
  // for all three nets, batch 100, replay 10,000, 100 warm-up steps, γ 0.99, τ 0.005, exploration
  // 0.1, target noise 0.2 clipped ±0.5, actor every 2 steps. RLtools acts in [−1, 1]; noise here
  // is in units of the half-range, which is the same thing.
  static TD3Options RLtoolsPendulum();

  // Throws InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "td3") const;
};

// What one Update did (losses as CleanRL logs them).
struct TD3UpdateStats {
  std::int64_t update = 0;     // n, this update's 1-based count
  double qf1_loss = 0.0;       // L_1 = mean (Q1(s, a) − y)², before the step
  double qf2_loss = 0.0;       // L_2
  double qf1_mean = 0.0;       // mean Q1(s, a) (CleanRL's qf1_values)
  double qf2_mean = 0.0;       // mean Q2(s, a)
  double target_mean = 0.0;    // mean y
  bool actor_updated = false;  // this was a delayed actor + target update
  double actor_loss = 0.0;     // −mean Q1(s, μ(s)) before the actor step; 0 unless actor_updated
};

class TD3 {
 public:
  // Builds the actor and both critics (PyTorch-default init from `init_rng`, in CleanRL's order:
  // actor, qf1, qf2) and copies them into the targets. Validates the options and the bounds
  // (InvalidArgument "td3.<field>" / "td3.action_bounds.low[j]").
  TD3(int obs_dim,
      const Eigen::VectorXd& action_low,
      const Eigen::VectorXd& action_high,
      TD3Options options,
      Rng& init_rng);

  // One TD3 update on `batch` (see the top of this file). `rng` draws the smoothing noise.
  TD3UpdateStats Update(const ReplayBatch& batch,
                        Rng& rng,
                        ActionGradientTransform* transform = nullptr);

  // The actor part of an update, exposed for tests and tools: fills actor().grads() with
  // dL_actor/dθ at `states` (through the optional transform) and returns L_actor before any
  // transform. UpdateActor adds the Adam step. Neither touches the targets.
  double ComputeActorGradient(const Eigen::Ref<const Eigen::MatrixXf>& states,
                              ActionGradientTransform* transform = nullptr);
  double UpdateActor(const Eigen::Ref<const Eigen::MatrixXf>& states,
                     ActionGradientTransform* transform = nullptr);

  // Acting: a = μ(s), and a = clip(μ(s) + N(0, (exploration_noise · scale)²), low, high).
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action);
  void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
               Rng& rng,
               Eigen::Ref<Eigen::VectorXd> action);
  // Uniform in the box (warm-up steps).
  void RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) const;

  const TD3Options& options() const { return options_; }
  const ActionBounds& bounds() const { return bounds_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return bounds_.dim(); }
  std::int64_t num_updates() const { return num_updates_; }
  std::int64_t num_actor_updates() const { return num_actor_updates_; }
  int threads() const { return options_.threads; }

  nn::Mlp& actor() { return actor_; }
  nn::Mlp& actor_target() { return actor_target_; }
  nn::Mlp& qf1() { return qf1_; }
  nn::Mlp& qf2() { return qf2_; }
  nn::Mlp& qf1_target() { return qf1_target_; }
  nn::Mlp& qf2_target() { return qf2_target_; }
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& qf1_optimizer() const { return qf1_adam_; }
  const nn::Adam& qf2_optimizer() const { return qf2_adam_; }

  // The last Update's intermediate values (valid until the next Update): the clipped smoothing
  // noise ε (action_dim × B), the target actions a' and the targets y (1 × B).
  const Eigen::MatrixXf& last_smoothing_noise() const { return noise_; }
  Eigen::Ref<const Eigen::MatrixXf> last_target_actions() const {
    return next_in_.bottomRows(action_dim());
  }
  const Eigen::MatrixXf& last_targets() const { return target_q_; }

  // The whole learning state, bit-exact: counters, the six networks and the three Adams
  // (record_tag "MNEMO-T3" v1, then agents/nn records). Load checks every architecture and size
  // against this agent (InvalidArgument naming the field) and changes nothing on error. The Rng
  // is the caller's (save it with Rng::Save).
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  // The persistent worker thread of threads = 2 (td3.cc). A copied agent gets its own worker.
  class Worker;
  struct WorkerDeleter {
    void operator()(Worker* w) const;
  };
  class WorkerHandle {
   public:
    explicit WorkerHandle(int threads);
    WorkerHandle(const WorkerHandle& other);
    WorkerHandle& operator=(const WorkerHandle& other);
    WorkerHandle(WorkerHandle&&) noexcept = default;
    WorkerHandle& operator=(WorkerHandle&&) noexcept = default;
    ~WorkerHandle() = default;
    Worker* get() const { return worker_.get(); }

   private:
    std::unique_ptr<Worker, WorkerDeleter> worker_;
  };

  void EnsureBatch(Eigen::Index b);
  // The steps of Update, each on its own networks, so that one or two threads run the same code.
  void TargetNoise(Eigen::Index b, Rng& rng);  // ε
  // [s'; μ_θ'(s')] in columns [begin, end) of next_in_, then a' = clip(μ_θ'(s') + ε) there.
  void TargetActorColumns(const ReplayBatch& batch,
                          Eigen::Index begin,
                          Eigen::Index end,
                          nn::GemmWorkspace& ws);
  void SmoothTargetActionColumns(Eigen::Index begin, Eigen::Index end);
  // g = ∂Q1/∂a at (s, μ_θ(s)) into action_grad_'s columns [begin, end), after the actor's
  // Forward of them (two threads; one thread runs DeterministicPolicyGradient).
  void ActionGradientColumns(const ReplayBatch& batch,
                             Eigen::Index begin,
                             Eigen::Index end,
                             nn::GemmWorkspace& ws);
  void Targets(const ReplayBatch& batch);  // y from Q1' (target_q_) and Q2'
  // Critic k's backward pass and Adam step on the last Forward on critic_in_; sums for the stats.
  void CriticStep(int k, double& sum_q, double& sum_sq);
  void UpdateTwoThreads(const ReplayBatch& batch,
                        Rng& rng,
                        ActionGradientTransform* transform,
                        TD3UpdateStats& stats,
                        double sum_q[2],
                        double sum_sq[2]);
  void WorkerPart();  // the worker's share of UpdateTwoThreads

  TD3Options options_;
  int obs_dim_;
  ActionBounds bounds_;
  nn::Mlp actor_, qf1_, qf2_, actor_target_, qf1_target_, qf2_target_;
  nn::Adam actor_adam_, qf1_adam_, qf2_adam_;
  std::int64_t num_updates_ = 0;
  std::int64_t num_actor_updates_ = 0;

  // Workspaces (B = batch columns).
  Eigen::MatrixXf noise_;        // ε             act × B
  Eigen::MatrixXf next_in_;      // [s'; a']      (obs + act) × B
  Eigen::MatrixXf target_q_;     // y             1 × B
  Eigen::MatrixXf critic_in_;    // [s; a]        (obs + act) × B
  Eigen::MatrixXf dq_[2];        // dL/dQ_k       1 × B, one per critic
  Eigen::MatrixXf actor_in_;     // [s; μ(s)]     (obs + act) × B
  Eigen::MatrixXf mu_;           // μ(s)          act × B
  Eigen::MatrixXf action_grad_;  // g = ∂Q1/∂a   act × B
  Eigen::MatrixXf ones_;         // 1             1 × B
  Eigen::MatrixXf obs_one_;      // acting input  obs × 1
  Eigen::VectorXf act_one_;      // acting output act

  // threads = 2: the worker, and what its part of the current Update needs.
  WorkerHandle worker_;
  const ReplayBatch* worker_batch_ = nullptr;
  bool worker_actor_update_ = false;
  double worker_sum_q_ = 0.0, worker_sum_sq_ = 0.0;
  Eigen::Index split_ = 0;        // the worker's columns are [split_, B)
  Eigen::Index param_split_ = 0;  // the worker's entries of θ are [param_split_, |θ|)
  nn::Adam::StepScalars actor_step_{};
  nn::GemmWorkspace worker_gemm_;  // the worker's packing buffers for the shared networks
};

}  // namespace mnemo::agents
