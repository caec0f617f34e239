#include "agents/td3/td3.h"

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

constexpr char kMagic[] = "MNEMO-T3";
constexpr std::uint32_t kVersion = 1;

void RequireHidden(const std::vector<int>& hidden, const std::string& field) {
  if (hidden.empty()) ThrowInvalid(field, "needs at least one hidden layer (got none)");
  for (std::size_t l = 0; l < hidden.size(); ++l)
    if (hidden[l] < 1)
      ThrowInvalid(field + "[" + std::to_string(l) + "]",
                   "must be >= 1 (got " + std::to_string(hidden[l]) + ")");
}

void RequireBatchShape(const ReplayBatch& b, int obs, int act) {
  const Eigen::Index n = b.size();
  if (n < 1) ThrowInvalid("td3.batch", "is empty");
  auto check = [n](const Eigen::MatrixXf& m, Eigen::Index rows, const char* field) {
    if (m.rows() != rows || m.cols() != n)
      ThrowInvalid(field, "shape " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
                              ", expected " + std::to_string(rows) + "x" + std::to_string(n));
  };
  check(b.obs, obs, "td3.batch.obs");
  check(b.action, act, "td3.batch.action");
  check(b.reward, 1, "td3.batch.reward");
  check(b.next_obs, obs, "td3.batch.next_obs");
  check(b.terminated, 1, "td3.batch.terminated");
}

}  // namespace

TD3Options TD3Options::CleanRLDefaults() {
  return TD3Options{};  // every default above is CleanRL's
}

TD3Options TD3Options::PaperDefaults() {
  TD3Options o;
  o.actor_hidden = {400, 300};              // XuanCe actor_hidden_size
  o.critic_hidden = {400, 300};             // XuanCe critic_hidden_size
  o.activation = nn::Activation::kRelu;     // XuanCe leaky_relu: not in agents/nn
  o.actor_optimizer.learning_rate = 1e-3;   // XuanCe actor_learning_rate
  o.critic_optimizer.learning_rate = 1e-3;  // XuanCe critic_learning_rate
  o.gamma = 0.99;                           // XuanCe gamma
  o.tau = 0.005;                            // XuanCe tau
  o.policy_noise = 0.2;                     // not in XuanCe's config: TD3 paper's 0.2
  o.noise_clip = 0.5;                       // not in XuanCe's config: TD3 paper's 0.5
  o.policy_frequency = 2;                   // XuanCe actor_update_delay
  o.exploration_noise = 0.1;                // XuanCe start/end_noise 0.1
  o.batch_size = 256;                       // XuanCe batch_size
  o.buffer_size = 200'000;                  // XuanCe buffer_size
  o.learning_starts = 25'000;               // XuanCe start_training
  return o;
}

TD3Options TD3Options::RLtoolsPendulum() {
  TD3Options o;
  o.actor_hidden = {64, 64};
  o.critic_hidden = {64, 64};
  o.activation = nn::Activation::kRelu;
  o.actor_optimizer = {1e-3, 0.9, 0.999, 1e-7};
  o.critic_optimizer = {1e-3, 0.9, 0.999, 1e-7};
  o.gamma = 0.99;
  o.tau = 0.005;
  o.policy_noise = 0.2;
  o.noise_clip = 0.5;
  o.policy_frequency = 2;
  o.exploration_noise = 0.1;
  o.batch_size = 100;
  o.buffer_size = 10'000;
  o.learning_starts = 100;
  return o;
}

void TD3Options::Validate(std::string_view field) const {
  const std::string f(field);
  RequireHidden(actor_hidden, f + ".actor_hidden");
  RequireHidden(critic_hidden, f + ".critic_hidden");
  actor_optimizer.Validate(f + ".actor_optimizer");
  critic_optimizer.Validate(f + ".critic_optimizer");
  RequireInRange(gamma, 0.0, 1.0, f + ".gamma");
  RequireInRange(tau, 0.0, 1.0, f + ".tau");
  RequireNonNegative(policy_noise, f + ".policy_noise");
  RequireNonNegative(noise_clip, f + ".noise_clip");
  if (policy_frequency < 1)
    ThrowInvalid(f + ".policy_frequency",
                 "must be >= 1 (got " + std::to_string(policy_frequency) + ")");
  RequireNonNegative(exploration_noise, f + ".exploration_noise");
  if (batch_size < 1)
    ThrowInvalid(f + ".batch_size", "must be >= 1 (got " + std::to_string(batch_size) + ")");
  if (buffer_size < 1)
    ThrowInvalid(f + ".buffer_size", "must be >= 1 (got " + std::to_string(buffer_size) + ")");
  if (learning_starts < 0)
    ThrowInvalid(f + ".learning_starts",
                 "must be >= 0 (got " + std::to_string(learning_starts) + ")");
}

TD3::TD3(int obs_dim,
         const Eigen::VectorXd& action_low,
         const Eigen::VectorXd& action_high,
         TD3Options options,
         Rng& init_rng)
    : options_((options.Validate(), std::move(options))),
      obs_dim_(obs_dim >= 1 ? obs_dim
                            : (ThrowInvalid("td3.obs_dim",
                                            "must be >= 1 (got " + std::to_string(obs_dim) + ")"),
                               0)),
      bounds_(ActionBounds::FromBox(action_low, action_high, "td3.action_bounds")),
      actor_(
          DeterministicActorOptions(obs_dim, options_.actor_hidden, options_.activation, bounds_)),
      qf1_(QCriticOptions(obs_dim, bounds_.dim(), options_.critic_hidden, options_.activation)),
      qf2_(qf1_.options()),
      actor_target_(actor_.options()),
      qf1_target_(qf1_.options()),
      qf2_target_(qf1_.options()),
      actor_adam_(actor_, options_.actor_optimizer),
      qf1_adam_(qf1_, options_.critic_optimizer),
      qf2_adam_(qf2_, options_.critic_optimizer) {
  // CleanRL's construction order: actor, qf1, qf2 drawn; targets load_state_dict copies.
  nn::InitPyTorchDefault(actor_, init_rng);
  nn::InitPyTorchDefault(qf1_, init_rng);
  nn::InitPyTorchDefault(qf2_, init_rng);
  actor_target_.CopyParamsFrom(actor_);
  qf1_target_.CopyParamsFrom(qf1_);
  qf2_target_.CopyParamsFrom(qf2_);
  obs_one_.resize(obs_dim_, 1);
  act_one_.resize(action_dim());
  EnsureBatch(options_.batch_size);
  // Run every network once at full batch and at batch 1, forward and backward, so that their
  // workspaces reach their final sizes here and not inside the first Update.
  for (Eigen::Index b : {Eigen::Index{options_.batch_size}, Eigen::Index{1}}) {
    const Eigen::MatrixXf s = Eigen::MatrixXf::Zero(obs_dim_, b);
    const Eigen::MatrixXf sa = Eigen::MatrixXf::Zero(obs_dim_ + action_dim(), b);
    for (nn::Mlp* net : {&actor_, &actor_target_}) {
      net->Forward(s);
      net->Backward(Eigen::MatrixXf::Zero(action_dim(), b), nn::ParamGrad::kOverwrite, true);
      net->ZeroGrad();
    }
    for (nn::Mlp* net : {&qf1_, &qf2_, &qf1_target_, &qf2_target_}) {
      net->Forward(sa);
      net->Backward(Eigen::MatrixXf::Zero(1, b), nn::ParamGrad::kOverwrite, true);
      net->ZeroGrad();
    }
  }
}

void TD3::EnsureBatch(Eigen::Index b) {
  if (ones_.cols() == b) return;
  const int act = action_dim();
  noise_.resize(act, b);
  next_in_.resize(obs_dim_ + act, b);
  target_q_.resize(1, b);
  critic_in_.resize(obs_dim_ + act, b);
  dq_.resize(1, b);
  actor_in_.resize(obs_dim_ + act, b);
  mu_.resize(act, b);
  action_grad_.resize(act, b);
  ones_.setOnes(1, b);
}

TD3UpdateStats TD3::Update(const ReplayBatch& batch, Rng& rng, ActionGradientTransform* transform) {
  RequireBatchShape(batch, obs_dim_, action_dim());
  const Eigen::Index b = batch.size();
  EnsureBatch(b);
  const int act = action_dim();
  const auto gamma = static_cast<float>(options_.gamma);
  TD3UpdateStats stats;
  stats.update = ++num_updates_;

  // --- Target-policy smoothing: ε = clip(policy_noise · z, ±noise_clip) ⊙ scale (TD3 paper §5.3).
  const auto sigma = static_cast<float>(options_.policy_noise);
  const auto clip = static_cast<float>(options_.noise_clip);
  for (Eigen::Index i = 0; i < b; ++i)
    for (int j = 0; j < act; ++j)
      noise_(j, i) =
          std::clamp(sigma * static_cast<float>(rng.Normal()), -clip, clip) * bounds_.scale[j];
  // a' = clip(μ_θ'(s') + ε, low, high), written straight into the target critics' input [s'; a'].
  next_in_.topRows(obs_dim_) = batch.next_obs;
  next_in_.bottomRows(act) = actor_target_.Forward(batch.next_obs) + noise_;
  for (Eigen::Index i = 0; i < b; ++i)
    for (int j = 0; j < act; ++j)
      next_in_(obs_dim_ + j, i) =
          std::clamp(next_in_(obs_dim_ + j, i), bounds_.low[j], bounds_.high[j]);

  // --- Clipped double-Q target: y = r + γ (1 − d) min(Q1'(s', a'), Q2'(s', a')).
  target_q_ = qf1_target_.Forward(next_in_);           // Q1'(s', a'), overwritten by y below
  const auto q2_next = qf2_target_.Forward(next_in_);  // Q2'(s', a')
  for (Eigen::Index i = 0; i < b; ++i) {
    const float min_q = std::min(target_q_(0, i), q2_next(0, i));
    target_q_(0, i) = batch.reward(0, i) + ((1.0f - batch.terminated(0, i)) * gamma) * min_q;
  }

  // --- Critic losses L_k = mean (Q_k(s, a) − y)² and one Adam step each; dL/dQ_k = 2 (Q_k − y)/B.
  critic_in_.topRows(obs_dim_) = batch.obs;
  critic_in_.bottomRows(act) = batch.action;
  const float two_over_b = 2.0f / static_cast<float>(b);
  double sum_q[2] = {0.0, 0.0}, sum_sq[2] = {0.0, 0.0};
  nn::Mlp* critics[2] = {&qf1_, &qf2_};
  nn::Adam* adams[2] = {&qf1_adam_, &qf2_adam_};
  for (int k = 0; k < 2; ++k) {
    const auto q = critics[k]->Forward(critic_in_);
    for (Eigen::Index i = 0; i < b; ++i) {
      const float residual = q(0, i) - target_q_(0, i);
      dq_(0, i) = two_over_b * residual;
      sum_q[k] += q(0, i);
      sum_sq[k] += static_cast<double>(residual) * residual;
    }
    critics[k]->Backward(dq_, nn::ParamGrad::kOverwrite);
    adams[k]->Step(*critics[k]);
  }
  const double inv_b = 1.0 / static_cast<double>(b);
  stats.qf1_loss = sum_sq[0] * inv_b;
  stats.qf2_loss = sum_sq[1] * inv_b;
  stats.qf1_mean = sum_q[0] * inv_b;
  stats.qf2_mean = sum_q[1] * inv_b;
  stats.target_mean = target_q_.cast<double>().mean();

  // --- Delayed actor and target updates, every policy_frequency-th update.
  if (num_updates_ % options_.policy_frequency == 0) {
    stats.actor_updated = true;
    stats.actor_loss = UpdateActor(batch.obs, transform);
    nn::PolyakUpdate(actor_, actor_target_, options_.tau);  // θ' ← τ θ + (1 − τ) θ'
    nn::PolyakUpdate(qf1_, qf1_target_, options_.tau);      // φ1' ← τ φ1 + (1 − τ) φ1'
    nn::PolyakUpdate(qf2_, qf2_target_, options_.tau);      // φ2' ← τ φ2 + (1 − τ) φ2'
  }
  return stats;
}

double TD3::ComputeActorGradient(const Eigen::Ref<const Eigen::MatrixXf>& states,
                                 ActionGradientTransform* transform) {
  if (states.rows() != obs_dim_ || states.cols() < 1)
    ThrowInvalid("td3.states", "shape " + std::to_string(states.rows()) + "x" +
                                   std::to_string(states.cols()) + ", expected " +
                                   std::to_string(obs_dim_) + "xB, B >= 1");
  EnsureBatch(states.cols());
  return DeterministicPolicyGradient(actor_, qf1_, states, actor_in_, mu_, action_grad_, ones_,
                                     transform, num_actor_updates_);
}

double TD3::UpdateActor(const Eigen::Ref<const Eigen::MatrixXf>& states,
                        ActionGradientTransform* transform) {
  const double loss = ComputeActorGradient(states, transform);
  actor_adam_.Step(actor_);
  ++num_actor_updates_;
  return loss;
}

void TD3::Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action) {
  RequireSize(obs.size(), obs_dim_, "td3.act.obs");
  RequireSize(action.size(), action_dim(), "td3.act.action");
  ActDeterministic(actor_, obs, obs_one_, act_one_, action);
}

void TD3::Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
                  Rng& rng,
                  Eigen::Ref<Eigen::VectorXd> action) {
  RequireSize(obs.size(), obs_dim_, "td3.explore.obs");
  RequireSize(action.size(), action_dim(), "td3.explore.action");
  obs_one_.col(0) = obs.cast<float>();
  act_one_ = actor_.Forward(obs_one_).col(0);
  AddExplorationNoise(bounds_, options_.exploration_noise, rng, act_one_);
  action = act_one_.cast<double>();
}

void TD3::RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) const {
  RequireSize(action.size(), action_dim(), "td3.random_action.action");
  SampleUniformAction(bounds_, rng, action);
}

void TD3::Save(std::ostream& out) const {
  WriteRecordTag(out, kMagic, kVersion);
  nn::BinaryWriter w(out);
  w.I64(num_updates_);
  w.I64(num_actor_updates_);
  for (const nn::Mlp* net : {&actor_, &actor_target_, &qf1_, &qf2_, &qf1_target_, &qf2_target_})
    net->Save(out);
  for (const nn::Adam* adam : {&actor_adam_, &qf1_adam_, &qf2_adam_}) adam->Save(out);
}

void TD3::Load(std::istream& in) {
  ReadRecordTag(in, kMagic, kVersion, "td3");
  nn::BinaryReader r(in);
  const std::int64_t updates = r.I64("td3.num_updates");
  const std::int64_t actor_updates = r.I64("td3.num_actor_updates");
  if (updates < 0 || actor_updates < 0 || actor_updates > updates)
    ThrowInvalid("td3.num_actor_updates", "stored counters " + std::to_string(updates) + " / " +
                                              std::to_string(actor_updates) + " are inconsistent");
  // Load into copies, then commit, so that an error leaves this agent as it was.
  nn::Mlp actor = actor_, actor_target = actor_target_, qf1 = qf1_, qf2 = qf2_,
          qf1_target = qf1_target_, qf2_target = qf2_target_;
  nn::Adam actor_adam = actor_adam_, qf1_adam = qf1_adam_, qf2_adam = qf2_adam_;
  for (nn::Mlp* net : {&actor, &actor_target, &qf1, &qf2, &qf1_target, &qf2_target}) net->Load(in);
  for (nn::Adam* adam : {&actor_adam, &qf1_adam, &qf2_adam}) adam->Load(in);
  actor_.CopyParamsFrom(actor);
  actor_target_.CopyParamsFrom(actor_target);
  qf1_.CopyParamsFrom(qf1);
  qf2_.CopyParamsFrom(qf2);
  qf1_target_.CopyParamsFrom(qf1_target);
  qf2_target_.CopyParamsFrom(qf2_target);
  actor_adam_ = std::move(actor_adam);
  qf1_adam_ = std::move(qf1_adam);
  qf2_adam_ = std::move(qf2_adam);
  num_updates_ = updates;
  num_actor_updates_ = actor_updates;
}

}  // namespace mnemo::agents
