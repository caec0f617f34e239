#include "agents/ddpg/ddpg.h"

#include <algorithm>
#include <istream>
#include <ostream>
#include <string>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/init.h"
#include "agents/nn/param_ops.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kDdpgMagic[] = "MNEMO-DD";
constexpr std::uint32_t kDdpgVersion = 1;

void RequireBatchShape(const ReplayBatch& b, int obs, int act) {
  const Eigen::Index n = b.size();
  if (n < 1) ThrowInvalid("ddpg.batch", "is empty");
  auto check = [n](const Eigen::MatrixXf& m, Eigen::Index rows, const char* field) {
    if (m.rows() != rows || m.cols() != n)
      ThrowInvalid(field, "shape " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
                              ", expected " + std::to_string(rows) + "x" + std::to_string(n));
  };
  check(b.obs, obs, "ddpg.batch.obs");
  check(b.action, act, "ddpg.batch.action");
  check(b.reward, 1, "ddpg.batch.reward");
  check(b.next_obs, obs, "ddpg.batch.next_obs");
  check(b.terminated, 1, "ddpg.batch.terminated");
}

}  // namespace

DDPGOptions DDPGOptions::CleanRLDefaults() {
  return DDPGOptions{};  // every default above is CleanRL's
}

DDPGOptions DDPGOptions::PaperDefaults() {
  DDPGOptions o;
  o.actor_hidden = {400, 300};                // XuanCe actor_hidden_size
  o.critic_hidden = {400, 300};               // XuanCe critic_hidden_size
  o.activation = nn::Activation::kLeakyRelu;  // XuanCe leaky_relu (slope 0.01)
  o.actor_optimizer.learning_rate = 1e-3;     // XuanCe actor_learning_rate
  o.critic_optimizer.learning_rate = 1e-3;    // XuanCe critic_learning_rate
  o.gamma = 0.99;                             // XuanCe gamma
  o.tau = 0.005;                              // XuanCe tau
  o.policy_frequency = 1;                     // XuanCe DDPG: no actor delay
  o.exploration_noise = 0.5;                  // XuanCe start_noise
  o.exploration_noise_final = 0.1;            // XuanCe end_noise
  o.batch_size = 100;                         // XuanCe batch_size
  o.buffer_size = 200'000;                    // XuanCe buffer_size
  o.learning_starts = 10'000;                 // XuanCe start_training
  return o;
}

double DDPGOptions::ExplorationSigma(double fraction) const {
  const double f = std::clamp(fraction, 0.0, 1.0);
  return exploration_noise + (exploration_noise_final - exploration_noise) * f;
}

void DDPGOptions::Validate(std::string_view field) const {
  const std::string f(field);
  nn::RequireHiddenSizes(actor_hidden, f + ".actor_hidden");
  nn::RequireHiddenSizes(critic_hidden, f + ".critic_hidden");
  actor_optimizer.Validate(f + ".actor_optimizer");
  critic_optimizer.Validate(f + ".critic_optimizer");
  RequireInRange(gamma, 0.0, 1.0, f + ".gamma");
  RequireInRange(tau, 0.0, 1.0, f + ".tau");
  if (policy_frequency < 1)
    ThrowInvalid(f + ".policy_frequency",
                 "must be >= 1 (got " + std::to_string(policy_frequency) + ")");
  RequireNonNegative(exploration_noise, f + ".exploration_noise");
  RequireNonNegative(exploration_noise_final, f + ".exploration_noise_final");
  if (batch_size < 1)
    ThrowInvalid(f + ".batch_size", "must be >= 1 (got " + std::to_string(batch_size) + ")");
  if (buffer_size < 1)
    ThrowInvalid(f + ".buffer_size", "must be >= 1 (got " + std::to_string(buffer_size) + ")");
  if (learning_starts < 0)
    ThrowInvalid(f + ".learning_starts",
                 "must be >= 0 (got " + std::to_string(learning_starts) + ")");
}

DDPG::DDPG(int obs_dim,
           const Eigen::VectorXd& action_low,
           const Eigen::VectorXd& action_high,
           DDPGOptions options,
           Rng& init_rng)
    : options_((options.Validate(), std::move(options))),
      obs_dim_(obs_dim >= 1 ? obs_dim
                            : (ThrowInvalid("ddpg.obs_dim",
                                            "must be >= 1 (got " + std::to_string(obs_dim) + ")"),
                               0)),
      bounds_(ActionBounds::FromBox(action_low, action_high, "ddpg.action_bounds")),
      actor_(
          DeterministicActorOptions(obs_dim, options_.actor_hidden, options_.activation, bounds_)),
      qf1_(QCriticOptions(obs_dim, bounds_.dim(), options_.critic_hidden, options_.activation)),
      actor_target_(actor_.options()),
      qf1_target_(qf1_.options()),
      actor_adam_(actor_, options_.actor_optimizer),
      qf1_adam_(qf1_, options_.critic_optimizer) {
  // CleanRL's construction order: actor, qf1 drawn; targets load_state_dict copies.
  nn::InitPyTorchDefault(actor_, init_rng);
  nn::InitPyTorchDefault(qf1_, init_rng);
  actor_target_.CopyParamsFrom(actor_);
  qf1_target_.CopyParamsFrom(qf1_);
  obs_one_.resize(obs_dim_, 1);
  act_one_.resize(action_dim());
  EnsureBatch(options_.batch_size);
  // Size every network's workspaces now (full batch and batch 1), not in the first Update.
  for (Eigen::Index b : {Eigen::Index{options_.batch_size}, Eigen::Index{1}}) {
    const Eigen::MatrixXf s = Eigen::MatrixXf::Zero(obs_dim_, b);
    const Eigen::MatrixXf sa = Eigen::MatrixXf::Zero(obs_dim_ + action_dim(), b);
    for (nn::Mlp* net : {&actor_, &actor_target_}) {
      net->Forward(s);
      net->Backward(Eigen::MatrixXf::Zero(action_dim(), b), nn::ParamGrad::kOverwrite, true);
      net->ZeroGrad();
    }
    for (nn::Mlp* net : {&qf1_, &qf1_target_}) {
      net->Forward(sa);
      net->Backward(Eigen::MatrixXf::Zero(1, b), nn::ParamGrad::kOverwrite, true);
      net->ZeroGrad();
    }
  }
}

void DDPG::EnsureBatch(Eigen::Index b) {
  if (ones_.cols() == b) return;
  const int act = action_dim();
  next_in_.resize(obs_dim_ + act, b);
  target_q_.resize(1, b);
  critic_in_.resize(obs_dim_ + act, b);
  dq_.resize(1, b);
  actor_in_.resize(obs_dim_ + act, b);
  mu_.resize(act, b);
  action_grad_.resize(act, b);
  ones_.setOnes(1, b);
}

DDPGUpdateStats DDPG::Update(const ReplayBatch& batch,
                             Rng& /*rng*/,
                             ActionGradientTransform* transform) {
  RequireBatchShape(batch, obs_dim_, action_dim());
  const Eigen::Index b = batch.size();
  EnsureBatch(b);
  const int act = action_dim();
  const auto gamma = static_cast<float>(options_.gamma);
  DDPGUpdateStats stats;
  stats.update = ++num_updates_;

  // --- Target: y = r + γ (1 − d) Q'(s', μ'(s')) (Alg. 2 line 8).
  next_in_.topRows(obs_dim_) = batch.next_obs;
  next_in_.bottomRows(act) = actor_target_.Forward(batch.next_obs);
  target_q_ = qf1_target_.Forward(next_in_);  // Q'(s', μ'(s')), overwritten by y below
  for (Eigen::Index i = 0; i < b; ++i)
    target_q_(0, i) =
        batch.reward(0, i) + ((1.0f - batch.terminated(0, i)) * gamma) * target_q_(0, i);

  // --- Critic loss L = mean (Q(s, a) − y)², one Adam step; dL/dQ = 2 (Q − y)/B (line 9).
  critic_in_.topRows(obs_dim_) = batch.obs;
  critic_in_.bottomRows(act) = batch.action;
  const float two_over_b = 2.0f / static_cast<float>(b);
  double sum_q = 0.0, sum_sq = 0.0;
  const auto q = qf1_.Forward(critic_in_);
  for (Eigen::Index i = 0; i < b; ++i) {
    const float residual = q(0, i) - target_q_(0, i);
    dq_(0, i) = two_over_b * residual;
    sum_q += q(0, i);
    sum_sq += static_cast<double>(residual) * residual;
  }
  qf1_.Backward(dq_, nn::ParamGrad::kOverwrite);
  qf1_adam_.Step(qf1_);
  const double inv_b = 1.0 / static_cast<double>(b);
  stats.qf1_loss = sum_sq * inv_b;
  stats.qf1_mean = sum_q * inv_b;
  stats.target_mean = target_q_.cast<double>().mean();

  // --- Actor and target updates, every policy_frequency-th update (lines 10–17).
  if (num_updates_ % options_.policy_frequency == 0) {
    stats.actor_updated = true;
    stats.actor_loss = UpdateActor(batch.obs, transform);
    nn::PolyakUpdate(actor_, actor_target_, options_.tau);  // θ' ← τ θ + (1 − τ) θ'
    nn::PolyakUpdate(qf1_, qf1_target_, options_.tau);      // φ' ← τ φ + (1 − τ) φ'
  }
  return stats;
}

double DDPG::ComputeActorGradient(const Eigen::Ref<const Eigen::MatrixXf>& states,
                                  ActionGradientTransform* transform) {
  if (states.rows() != obs_dim_ || states.cols() < 1)
    ThrowInvalid("ddpg.states", "shape " + std::to_string(states.rows()) + "x" +
                                    std::to_string(states.cols()) + ", expected " +
                                    std::to_string(obs_dim_) + "xB, B >= 1");
  EnsureBatch(states.cols());
  return DeterministicPolicyGradient(actor_, qf1_, states, actor_in_, mu_, action_grad_, ones_,
                                     transform, num_actor_updates_);
}

double DDPG::UpdateActor(const Eigen::Ref<const Eigen::MatrixXf>& states,
                         ActionGradientTransform* transform) {
  const double loss = ComputeActorGradient(states, transform);
  actor_adam_.Step(actor_);
  ++num_actor_updates_;
  return loss;
}

void DDPG::Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action) {
  RequireSize(obs.size(), obs_dim_, "ddpg.act.obs");
  RequireSize(action.size(), action_dim(), "ddpg.act.action");
  ActDeterministic(actor_, obs, obs_one_, act_one_, action);
}

void DDPG::Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
                   Rng& rng,
                   Eigen::Ref<Eigen::VectorXd> action) {
  Explore(obs, options_.exploration_noise, rng, action);
}

void DDPG::Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
                   double sigma,
                   Rng& rng,
                   Eigen::Ref<Eigen::VectorXd> action) {
  RequireSize(obs.size(), obs_dim_, "ddpg.explore.obs");
  RequireSize(action.size(), action_dim(), "ddpg.explore.action");
  RequireNonNegative(sigma, "ddpg.explore.sigma");
  obs_one_.col(0) = obs.cast<float>();
  act_one_ = actor_.Forward(obs_one_).col(0);
  AddExplorationNoise(bounds_, sigma, rng, act_one_);
  action = act_one_.cast<double>();
}

void DDPG::RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) const {
  RequireSize(action.size(), action_dim(), "ddpg.random_action.action");
  SampleUniformAction(bounds_, rng, action);
}

void DDPG::Save(std::ostream& out) const {
  WriteRecordTag(out, kDdpgMagic, kDdpgVersion);
  nn::BinaryWriter w(out);
  w.I64(num_updates_);
  w.I64(num_actor_updates_);
  for (const nn::Mlp* net : {&actor_, &actor_target_, &qf1_, &qf1_target_}) net->Save(out);
  for (const nn::Adam* adam : {&actor_adam_, &qf1_adam_}) adam->Save(out);
}

void DDPG::Load(std::istream& in) {
  ReadRecordTag(in, kDdpgMagic, kDdpgVersion, "ddpg");
  nn::BinaryReader r(in);
  const std::int64_t updates = r.I64("ddpg.num_updates");
  const std::int64_t actor_updates = r.I64("ddpg.num_actor_updates");
  if (updates < 0 || actor_updates < 0 || actor_updates > updates)
    ThrowInvalid("ddpg.num_actor_updates", "stored counters " + std::to_string(updates) + " / " +
                                               std::to_string(actor_updates) + " are inconsistent");
  nn::Mlp actor = actor_, actor_target = actor_target_, qf1 = qf1_, qf1_target = qf1_target_;
  nn::Adam actor_adam = actor_adam_, qf1_adam = qf1_adam_;
  for (nn::Mlp* net : {&actor, &actor_target, &qf1, &qf1_target}) net->Load(in);
  for (nn::Adam* adam : {&actor_adam, &qf1_adam}) adam->Load(in);
  actor_.CopyParamsFrom(actor);
  actor_target_.CopyParamsFrom(actor_target);
  qf1_.CopyParamsFrom(qf1);
  qf1_target_.CopyParamsFrom(qf1_target);
  actor_adam_ = std::move(actor_adam);
  qf1_adam_ = std::move(qf1_adam);
  num_updates_ = updates;
  num_actor_updates_ = actor_updates;
}

}  // namespace mnemo::agents
