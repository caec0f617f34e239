// What DDPG and TD3 share (TD3 is DDPG with clipped double-Q, target-policy smoothing and delayed
// actor updates; Fujimoto et al. 2018): the action bounds, the network shapes, acting, and the
// seam through which Mnemo-G (the paper's Alg. 2, lines 12–16; eq. 8–12) changes the actor update.
//
// Networks (CleanRL's ddpg/td3_continuous_action.py): the actor μ_θ(s) is an MLP ending in the
// ScaledTanh head a = bias + scale ⊙ tanh z, scale = (high − low)/2, bias = (high + low)/2, so
// μ(s) ∈ [low, high]; a critic Q_φ(s, a) is an MLP on the concatenation [s; a] with one linear
// output. Minibatches are features × batch (agents/nn/layers.h).
//
// Acting: deterministic a = μ(s); exploration a = clip(μ(s) + ε, low, high), ε_j ~ N(0,
// (σ·scale_j)²) (CleanRL: `actions += torch.normal(0, actor.action_scale * exploration_noise)`,
// then
// `.clip(low, high)`); warm-up actions uniform in [low, high] (CleanRL: action_space.sample()).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string_view>
#include <vector>

#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::agents {

// Per-dimension action bounds, finite with low < high.
struct ActionBounds {
  Eigen::VectorXf low, high;
  Eigen::VectorXf scale;  // (high − low)/2: CleanRL's action_scale
  Eigen::VectorXf bias;   // (high + low)/2: CleanRL's action_bias
  int dim() const { return static_cast<int>(low.size()); }

  // InvalidArgument("<field>.low[j]: …") on a size mismatch, an empty or non-finite bound, or
  // low >= high.
  static ActionBounds FromBox(const Eigen::VectorXd& low,
                              const Eigen::VectorXd& high,
                              std::string_view field);
};

nn::MlpOptions DeterministicActorOptions(int obs_dim,
                                         const std::vector<int>& hidden,
                                         nn::Activation activation,
                                         const ActionBounds& bounds);
nn::MlpOptions QCriticOptions(int obs_dim,
                              int action_dim,
                              const std::vector<int>& hidden,
                              nn::Activation activation);

// a ← clip(a + σ · scale ⊙ z, low, high), z_j ~ N(0, 1) drawn for j = 0, 1, … in order, in float
// as CleanRL's torch tensors are. σ >= 0.
void AddExplorationNoise(const ActionBounds& bounds,
                         double sigma,
                         Rng& rng,
                         Eigen::Ref<Eigen::VectorXf> action);
// a_j ~ U(low_j, high_j), j in order (warm-up steps).
void SampleUniformAction(const ActionBounds& bounds, Rng& rng, Eigen::Ref<Eigen::VectorXd> action);

// Q and ∂Q/∂a of one critic at the current minibatch's states and caller-chosen actions. Handed to
// an ActionGradientTransform so that it can evaluate the critic at a perturbed action (eq. 11–12).
// Uses the agent's preallocated workspaces: Evaluate does not allocate. It overwrites the critic's
// forward cache (the actor's is untouched, so the actor's backward pass is unaffected).
class CriticProbe {
 public:
  // `input` is (obs_dim + action_dim) × B with the states already in its top rows; `ones` is 1 × B.
  CriticProbe(nn::Mlp& critic, Eigen::MatrixXf& input, const Eigen::MatrixXf& ones, int obs_dim)
      : critic_(critic), input_(input), ones_(ones), obs_dim_(obs_dim) {}

  Eigen::Index batch_size() const { return input_.cols(); }
  int action_dim() const { return static_cast<int>(input_.rows()) - obs_dim_; }

  // q(0, i) = Q(s_i, a_i) and dq_da.col(i) = ∂Q/∂a at (s_i, a_i), for actions: action_dim × B.
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                Eigen::Ref<Eigen::MatrixXf> q,
                Eigen::Ref<Eigen::MatrixXf> dq_da);

 private:
  nn::Mlp& critic_;
  Eigen::MatrixXf& input_;
  const Eigen::MatrixXf& ones_;
  int obs_dim_;
};

// The one seam for Mnemo-G in the deterministic actor update. The update computes, for the
// minibatch states s_i (obs_dim × B) and the actor's actions a_i = μ_θ(s_i) (action_dim × B), the
// per-sample action-gradients g_i = ∂Q1/∂a |_(s_i, μ(s_i)) (action_dim × B, eq. 8; NOT divided by
// B), then calls Apply, which may overwrite `grads` (e.g. with the fused ∇_all of eq. 9, or with
// ∂Q/∂a at a perturbed action a_pert of eq. 11, obtained from `critic`), and finally backpropagates
// dL/da_i = −grads_i / B through the actor: θ moves along (1/B) Σ_i (∂μ/∂θ)ᵀ grads_i. Without a
// transform, or with one that leaves `grads` alone, this is the plain DDPG/TD3 actor update.
// `actor_update_index` counts the actor updates before this one (0 for the first), for schedules.
class ActionGradientTransform {
 public:
  virtual ~ActionGradientTransform() = default;
  virtual void Apply(const Eigen::Ref<const Eigen::MatrixXf>& states,
                     const Eigen::Ref<const Eigen::MatrixXf>& actions,
                     Eigen::Ref<Eigen::MatrixXf> grads,
                     CriticProbe& critic,
                     std::int64_t actor_update_index) = 0;
};

// The actor step shared by DDPG and TD3 (eq. 8 with the Mnemo-G seam above), into actor.grads():
//   a_i = μ_θ(s_i);  L = −(1/B) Σ_i Q(s_i, a_i);  g_i = ∂Q/∂a at (s_i, a_i)  (critic untouched);
//   g ← transform(g) when there is one;  dL/dθ = backprop of −g_i / B through the actor.
// `critic_in` ((obs + act) × B), `mu` and `action_grad` (act × B) and `ones` (1 × B) are the
// caller's workspaces, already sized for B = states.cols(). Returns L. Does not allocate.
double DeterministicPolicyGradient(nn::Mlp& actor,
                                   nn::Mlp& critic,
                                   const Eigen::Ref<const Eigen::MatrixXf>& states,
                                   Eigen::MatrixXf& critic_in,
                                   Eigen::MatrixXf& mu,
                                   Eigen::MatrixXf& action_grad,
                                   const Eigen::MatrixXf& ones,
                                   ActionGradientTransform* transform,
                                   std::int64_t actor_update_index);

// The same after the actor's forward pass: `mu` holds actor.Forward(states) and the actor's
// forward cache is still that call's (TD3's two-thread update runs the forward early, on the
// worker). DeterministicPolicyGradient is that forward followed by this.
double DeterministicPolicyGradientAfterForward(nn::Mlp& actor,
                                               nn::Mlp& critic,
                                               const Eigen::Ref<const Eigen::MatrixXf>& states,
                                               Eigen::MatrixXf& critic_in,
                                               const Eigen::MatrixXf& mu,
                                               Eigen::MatrixXf& action_grad,
                                               const Eigen::MatrixXf& ones,
                                               ActionGradientTransform* transform,
                                               std::int64_t actor_update_index);

// a = μ_θ(obs) for one observation, through the caller's obs × 1 / act workspaces.
void ActDeterministic(nn::Mlp& actor,
                      const Eigen::Ref<const Eigen::VectorXd>& obs,
                      Eigen::MatrixXf& obs_one,
                      Eigen::VectorXf& act_one,
                      Eigen::Ref<Eigen::VectorXd> action);

}  // namespace mnemo::agents
