#include "agents/ppo/ppo.h"

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/init.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kPpoMagic[] = "MNEMO-PO";
constexpr std::uint32_t kPpoVersion = 1;

void RequireAtLeast(std::int64_t v, std::int64_t lo, const std::string& field) {
  if (v < lo)
    ThrowInvalid(field, "must be >= " + std::to_string(lo) + " (got " + std::to_string(v) + ")");
}

// The conv stage of each network (none for the MLP torso).
std::optional<nn::Conv2dShape> TorsoConv(int obs_dim, const PPOOptions& o) {
  if (o.network == PpoNetwork::kMlp) return std::nullopt;
  return MinAtarConvShape(obs_dim, "ppo.network");
}

nn::MlpOptions CriticOptions(int obs_dim, const PPOOptions& o) {
  nn::MlpOptions m;
  m.input_dim = obs_dim;
  m.hidden = o.critic_hidden;
  m.output_dim = 1;
  m.activation = o.activation;
  m.conv = TorsoConv(obs_dim, o);
  return m;
}

DiagGaussianPolicyOptions GaussianOptions(int obs_dim, int action_dim, const PPOOptions& o) {
  DiagGaussianPolicyOptions g;
  g.obs_dim = obs_dim;
  g.action_dim = action_dim;
  g.hidden = o.actor_hidden;
  g.activation = o.activation;
  g.mean_head = o.mean_head;
  g.initial_std = o.initial_std;
  g.conv = TorsoConv(obs_dim, o);
  return g;
}

CategoricalPolicyOptions CategoricalOptions(int obs_dim, int num_actions, const PPOOptions& o) {
  CategoricalPolicyOptions c;
  c.obs_dim = obs_dim;
  c.num_actions = num_actions;
  c.hidden = o.actor_hidden;
  c.activation = o.activation;
  c.conv = TorsoConv(obs_dim, o);
  return c;
}

int ValidatedObsDim(int obs_dim) {
  RequireAtLeast(obs_dim, 1, "ppo.obs_dim");
  return obs_dim;
}

int ValidatedActionDim(int action_dim, PolicyKind kind) {
  RequireAtLeast(action_dim, kind == PolicyKind::kCategorical ? 2 : 1, "ppo.action_dim");
  return action_dim;
}

}  // namespace

std::string_view PpoNetworkName(PpoNetwork n) {
  switch (n) {
    case PpoNetwork::kMlp:
      return "mlp";
    case PpoNetwork::kMinAtarConv:
      return "minatar_conv";
  }
  return "?";
}

PpoNetwork ParsePpoNetwork(std::string_view name, std::string_view field) {
  for (PpoNetwork n : {PpoNetwork::kMlp, PpoNetwork::kMinAtarConv})
    if (PpoNetworkName(n) == name) return n;
  ThrowInvalid(field,
               "unknown network, expected mlp or minatar_conv (got " + std::string(name) + ")");
}

nn::Conv2dShape MinAtarConvShape(int obs_dim, std::string_view field) {
  constexpr int kCells = 10 * 10;  // MinAtar's 10×10 grid
  if (obs_dim < kCells || obs_dim % kCells != 0)
    ThrowInvalid(field,
                 "minatar_conv needs a 10x10xC grid observation (obs_dim a positive "
                 "multiple of 100), got an observation of dimension " +
                     std::to_string(obs_dim));
  // C×10×10 → 16 filters, 3×3, stride 1, valid → 16×8×8 (specs/minatar.md §8.1)
  return nn::Conv2dShape{obs_dim / kCells, 10, 10, 16, 3};
}

PPOOptions PPOOptions::CleanRLContinuous() {
  return PPOOptions{};  // every default above is CleanRL's ppo_continuous_action.py
}

PPOOptions PPOOptions::CleanRLDiscrete() {
  PPOOptions o;
  o.num_envs = 4;                      // num_envs
  o.num_steps = 128;                   // num_steps
  o.num_minibatches = 4;               // num_minibatches
  o.update_epochs = 4;                 // update_epochs
  o.optimizer.learning_rate = 2.5e-4;  // learning_rate (eps 1e-5 as the continuous script)
  o.anneal_lr = true;
  o.gamma = 0.99;
  o.gae_lambda = 0.95;
  o.clip_coef = 0.2;
  o.clip_vloss = true;
  o.vf_coef = 0.5;
  o.ent_coef = 0.01;  // ent_coef
  o.max_grad_norm = 0.5;
  o.total_timesteps = 500'000;
  return o;
}

PPOOptions PPOOptions::PaperDefaults() {
  PPOOptions o;
  o.num_envs = 16;                   // parallels
  o.num_steps = 256;                 // horizon_size
  o.num_minibatches = 8;             // n_minibatch
  o.update_epochs = 16;              // n_epoch
  o.optimizer.learning_rate = 4e-4;  // learning_rate
  o.anneal_lr = false;               // no decay key in the config
  o.gamma = 0.99;                    // gamma
  o.gae_lambda = 0.95;               // gae_lambda
  o.clip_coef = 0.2;                 // clip_range
  o.clip_vloss = false;              // no value-clip key
  o.vf_coef = 0.25;                  // vf_coef
  o.ent_coef = 0.0;                  // ent_coef
  o.max_grad_norm = 0.5;             // use_grad_clip, clip_grad_norm
  o.norm_adv = true;                 // use_advnorm
  o.actor_hidden = {256, 256};
  o.critic_hidden = {256, 256};
  o.activation = nn::Activation::kLeakyRelu;  // activation
  o.mean_head = nn::OutputHead::kTanh;        // activation_action
  o.total_timesteps = 1'000'000;              // running_steps
  return o;
}

PPOOptions PPOOptions::RLtoolsPendulum() {
  PPOOptions o;
  o.num_envs = 4;
  o.num_steps = 1024;
  o.num_minibatches = 16;  // minibatch 256 of 4096
  o.update_epochs = 2;
  o.optimizer = {1e-3, 0.9, 0.999, 1e-8};
  o.anneal_lr = false;
  o.gamma = 0.9;
  o.gae_lambda = 0.95;
  o.clip_coef = 0.2;
  o.clip_vloss = false;
  o.vf_coef = 1.0;  // with the ½ of L_v: ½ MSE
  o.ent_coef = 0.0;
  o.max_grad_norm = 0.0;  // no clipping
  o.norm_adv = true;
  o.actor_hidden = {64, 64};
  o.critic_hidden = {64, 64};
  o.activation = nn::Activation::kRelu;
  o.initial_std = 2.0;
  o.total_timesteps = 307'200;  // 75 updates
  return o;
}

PPOOptions PPOOptions::GymnaxMinAtar() {
  PPOOptions o;
  o.num_envs = 8;                    // blines: 64 (see ppo.h)
  o.num_steps = 128;                 // num_steps
  o.num_minibatches = 8;             // n_minibatch
  o.update_epochs = 4;               // epoch_ppo
  o.optimizer.learning_rate = 5e-4;  // lr_begin = lr_end
  o.anneal_lr = false;
  o.gamma = 0.999;      // gamma
  o.gae_lambda = 0.95;  // gae_lambda
  o.clip_coef = 0.2;    // clip_eps
  o.clip_vloss = true;
  o.vf_coef = 0.5;        // critic_coeff
  o.ent_coef = 0.01;      // entropy_coeff
  o.max_grad_norm = 0.5;  // max_grad_norm
  o.norm_adv = true;
  o.network = PpoNetwork::kMinAtarConv;  // the MinAtar paper's torso, not blines' MLP
  o.actor_hidden = {128};
  o.critic_hidden = {128};
  o.activation = nn::Activation::kRelu;  // the MinAtar DQN's ReLU after the conv and the FC
  o.total_timesteps = 10'000'000;        // num_train_steps
  return o;
}

void PPOOptions::Validate(std::string_view field) const {
  const std::string f(field);
  RequireAtLeast(num_envs, 1, f + ".num_envs");
  RequireAtLeast(num_steps, 1, f + ".num_steps");
  const std::int64_t batch = std::int64_t{num_envs} * num_steps;
  if (batch > std::numeric_limits<int>::max())
    ThrowInvalid(f + ".num_steps",
                 "num_envs × num_steps = " + std::to_string(batch) + " exceeds the index range");
  RequireInRange(gamma, 0.0, 1.0, f + ".gamma");
  RequireInRange(gae_lambda, 0.0, 1.0, f + ".gae_lambda");
  RequireAtLeast(update_epochs, 1, f + ".update_epochs");
  RequireAtLeast(num_minibatches, 1, f + ".num_minibatches");
  if (batch % num_minibatches != 0)
    ThrowInvalid(f + ".num_minibatches",
                 "must divide num_envs × num_steps = " + std::to_string(batch) + " (got " +
                     std::to_string(num_minibatches) + ")");
  if (norm_adv && batch / num_minibatches < 2)
    ThrowInvalid(f + ".num_minibatches", "leaves minibatches of " +
                                             std::to_string(batch / num_minibatches) +
                                             " sample; advantage normalisation needs >= 2 (got " +
                                             std::to_string(num_minibatches) + ")");
  RequirePositive(clip_coef, f + ".clip_coef");
  RequireNonNegative(vf_coef, f + ".vf_coef");
  RequireNonNegative(ent_coef, f + ".ent_coef");
  RequireNonNegative(max_grad_norm, f + ".max_grad_norm");
  optimizer.Validate(f + ".optimizer");
  if (target_kl) RequirePositive(*target_kl, f + ".target_kl");
  nn::RequireHiddenSizes(actor_hidden, f + ".actor_hidden");
  nn::RequireHiddenSizes(critic_hidden, f + ".critic_hidden");
  if (mean_head == nn::OutputHead::kScaledTanh)
    ThrowInvalid(f + ".mean_head", "must be identity or tanh (got scaled_tanh)");
  RequirePositive(initial_std, f + ".initial_std");
  RequireNonNegative(hidden_gain, f + ".hidden_gain");
  RequireNonNegative(actor_output_gain, f + ".actor_output_gain");
  RequireNonNegative(critic_output_gain, f + ".critic_output_gain");
  RequireAtLeast(total_timesteps, 1, f + ".total_timesteps");
}

double AnnealedLearningRate(double base_lr, std::int64_t iteration, std::int64_t num_iterations) {
  if (num_iterations < 1)
    ThrowInvalid("ppo.anneal.num_iterations",
                 "must be >= 1 (got " + std::to_string(num_iterations) + ")");
  if (iteration < 1 || iteration > num_iterations)
    ThrowInvalid("ppo.anneal.iteration", "must be in [1, " + std::to_string(num_iterations) +
                                             "] (got " + std::to_string(iteration) + ")");
  // frac = 1 − (iteration − 1)/num_iterations; lr = frac · lr₀ (CleanRL)
  const double frac =
      1.0 - (static_cast<double>(iteration) - 1.0) / static_cast<double>(num_iterations);
  return frac * base_lr;
}

PPO::PPO(int obs_dim, int action_dim, PolicyKind kind, PPOOptions options, Rng& init_rng)
    : options_((options.Validate(), std::move(options))),
      kind_(kind),
      obs_dim_(ValidatedObsDim(obs_dim)),
      action_dim_(ValidatedActionDim(action_dim, kind)),
      critic_(CriticOptions(obs_dim, options_)),
      actor_adam_(1, options_.optimizer),
      log_std_adam_(kind == PolicyKind::kDiagGaussian ? action_dim : 0, options_.optimizer),
      critic_adam_(critic_, options_.optimizer) {
  if (kind_ == PolicyKind::kDiagGaussian)
    gaussian_.emplace(GaussianOptions(obs_dim, action_dim, options_));
  else
    categorical_.emplace(CategoricalOptions(obs_dim, action_dim, options_));
  actor_adam_ = nn::Adam(actor(), options_.optimizer);
  // CleanRL's Agent.__init__ order: the critic's layers, then the actor's, then ℓ.
  nn::InitOrthogonal(critic_, options_.hidden_gain, options_.critic_output_gain, 0.0f, init_rng);
  if (gaussian_)
    gaussian_->InitOrthogonal(options_.hidden_gain, options_.actor_output_gain, init_rng);
  else
    categorical_->InitOrthogonal(options_.hidden_gain, options_.actor_output_gain, init_rng);
  obs_one_.setZero(obs_dim_, 1);
  EnsureMinibatch(options_.minibatch_size());
  // Every network once forward and backward at the minibatch and acting sizes, so that their
  // workspaces reach their final sizes here and not inside the first Update.
  for (Eigen::Index b : {Eigen::Index{options_.minibatch_size()}, Eigen::Index{options_.num_envs},
                         Eigen::Index{1}}) {
    const Eigen::MatrixXf s = Eigen::MatrixXf::Zero(obs_dim_, b);
    for (nn::Mlp* net : {&actor(), &critic_}) {
      net->Forward(s);
      net->Backward(Eigen::MatrixXf::Zero(net->output_dim(), b), nn::ParamGrad::kOverwrite);
      net->ZeroGrad();
    }
  }
  if (categorical_) act_log_softmax_.setZero(action_dim_, options_.num_envs);
}

nn::Mlp& PPO::actor() {
  return gaussian_ ? gaussian_->mean_net() : categorical_->logits_net();
}
const nn::Mlp& PPO::actor() const {
  return gaussian_ ? gaussian_->mean_net() : categorical_->logits_net();
}
Eigen::VectorXf& PPO::log_std() {
  return gaussian_ ? gaussian_->log_std() : no_log_std_;
}
const Eigen::VectorXf& PPO::log_std() const {
  return gaussian_ ? gaussian_->log_std() : no_log_std_;
}
Eigen::VectorXf& PPO::log_std_grad() {
  return gaussian_ ? gaussian_->log_std_grad() : no_log_std_;
}

void PPO::set_learning_rate(double lr) {
  actor_adam_.set_learning_rate(lr);
  log_std_adam_.set_learning_rate(lr);
  critic_adam_.set_learning_rate(lr);
}

RolloutBuffer PPO::MakeRolloutBuffer() const {
  return RolloutBuffer(options_.num_steps, options_.num_envs, obs_dim_, action_rows());
}

void PPO::EnsureMinibatch(Eigen::Index m) {
  if (mb_obs_.cols() == m) return;
  const int rows = action_rows();
  const int dist_rows = action_dim_;  // μ rows, or the n logits
  mb_obs_.resize(obs_dim_, m);
  mb_actions_.resize(rows, m);
  for (Eigen::MatrixXf* w : {&mb_old_logp_, &mb_adv_, &mb_returns_, &mb_values_, &new_logp_,
                             &entropy_, &ratio_logp_, &dlogp_, &dentropy_, &dvalue_})
    w->resize(1, m);
  dist_grad_.resize(dist_rows, m);
  anchor_grad_.resize(dist_rows, m);
  anchor_log_std_grad_.resize(kind_ == PolicyKind::kDiagGaussian ? action_dim_ : 0, 1);
  if (kind_ == PolicyKind::kCategorical) mb_log_softmax_.resize(action_dim_, m);
}

void PPO::RequireObs(const Eigen::Ref<const Eigen::MatrixXf>& obs, const char* field) const {
  if (obs.rows() != obs_dim_ || obs.cols() < 1)
    ThrowInvalid(field, "shape " + std::to_string(obs.rows()) + "x" + std::to_string(obs.cols()) +
                            ", expected " + std::to_string(obs_dim_) + "xB, B >= 1");
}

void PPO::Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> action) {
  RequireSize(obs.size(), obs_dim_, "ppo.act.obs");
  RequireSize(action.size(), action_rows(), "ppo.act.action");
  obs_one_.col(0) = obs.cast<float>();
  const auto out = actor().Forward(obs_one_);
  if (gaussian_)
    action = out.col(0).cast<double>();  // the mean
  else
    action[0] = CategoricalArgmax(out.col(0));
}

void PPO::ActingLogProb(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                        Eigen::Ref<Eigen::MatrixXf> log_probs) {
  if (gaussian_) {
    DiagGaussianLogProb(gaussian_->mean_net().output(), gaussian_->log_std(), actions, log_probs);
  } else {
    CategoricalLogProb(act_log_softmax_, actions, log_probs, "ppo.actions");
  }
}

void PPO::Sample(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                 Rng& rng,
                 Eigen::Ref<Eigen::MatrixXf> actions,
                 Eigen::Ref<Eigen::MatrixXf> log_probs,
                 Eigen::Ref<Eigen::MatrixXf> values) {
  RequireObs(obs, "ppo.sample.obs");
  const Eigen::Index b = obs.cols();
  if (actions.rows() != action_rows() || actions.cols() != b)
    ThrowInvalid("ppo.sample.actions", "has the wrong shape");
  if (log_probs.rows() != 1 || log_probs.cols() != b)
    ThrowInvalid("ppo.sample.log_probs", "has the wrong shape");
  if (values.rows() != 1 || values.cols() != b)
    ThrowInvalid("ppo.sample.values", "has the wrong shape");
  const auto out = actor().Forward(obs);
  if (gaussian_) {
    DiagGaussianSample(out, gaussian_->log_std(), rng, actions);  // a = μ + σ z
  } else {
    if (act_log_softmax_.cols() != b) act_log_softmax_.resize(action_dim_, b);
    CategoricalLogSoftmax(out, act_log_softmax_);
    CategoricalSample(act_log_softmax_, rng, actions);
  }
  ActingLogProb(actions, log_probs);
  values = critic_.Forward(obs);  // V(s)
}

void PPO::Value(const Eigen::Ref<const Eigen::MatrixXf>& obs, Eigen::Ref<Eigen::MatrixXf> values) {
  RequireObs(obs, "ppo.value.obs");
  if (values.rows() != 1 || values.cols() != obs.cols())
    ThrowInvalid("ppo.value.values", "has the wrong shape");
  values = critic_.Forward(obs);
}

void PPO::LogProb(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                  const Eigen::Ref<const Eigen::MatrixXf>& actions,
                  Eigen::Ref<Eigen::MatrixXf> log_probs) {
  RequireObs(obs, "ppo.log_prob.obs");
  const Eigen::Index b = obs.cols();
  if (actions.rows() != action_rows() || actions.cols() != b)
    ThrowInvalid("ppo.log_prob.actions", "has the wrong shape");
  if (log_probs.rows() != 1 || log_probs.cols() != b)
    ThrowInvalid("ppo.log_prob.log_probs", "has the wrong shape");
  const auto out = actor().Forward(obs);
  if (categorical_) {
    if (act_log_softmax_.cols() != b) act_log_softmax_.resize(action_dim_, b);
    CategoricalLogSoftmax(out, act_log_softmax_);
  }
  ActingLogProb(actions, log_probs);
}

PPOMinibatchLoss PPO::ComputeMinibatchGradient(const RolloutBuffer& buffer,
                                               std::span<const int> indices,
                                               PolicyAnchor* anchor,
                                               int epoch,
                                               int minibatch) {
  const auto m = static_cast<Eigen::Index>(indices.size());
  if (m < 1) ThrowInvalid("ppo.minibatch.indices", "is empty");
  if (buffer.obs_dim() != obs_dim_ || buffer.action_dim() != action_rows())
    ThrowInvalid("ppo.buffer.obs_dim", "buffer dimensions " + std::to_string(buffer.obs_dim()) +
                                           " / " + std::to_string(buffer.action_dim()) +
                                           ", this agent has " + std::to_string(obs_dim_) + " / " +
                                           std::to_string(action_rows()));
  EnsureMinibatch(m);
  // Gather the minibatch (b_obs[mb_inds] etc.).
  for (Eigen::Index c = 0; c < m; ++c) {
    const int k = indices[static_cast<std::size_t>(c)];
    if (k < 0 || k >= buffer.size())
      ThrowInvalid("ppo.minibatch.indices", "entry " + std::to_string(c) + " is " +
                                                std::to_string(k) + ", outside [0, " +
                                                std::to_string(buffer.size()) + ")");
    mb_obs_.col(c) = buffer.obs().col(k);
    mb_actions_.col(c) = buffer.actions().col(k);
    mb_old_logp_(0, c) = buffer.log_probs()(0, k);
    mb_adv_(0, c) = buffer.advantages()(0, k);
    mb_returns_(0, c) = buffer.returns()(0, k);
    mb_values_(0, c) = buffer.values()(0, k);
  }

  // The current distribution: log π_θ(a|s) and H at the minibatch.
  const nn::ConstMatrixMap dist = actor().Forward(mb_obs_);  // μ or z
  if (gaussian_) {
    DiagGaussianLogProb(dist, gaussian_->log_std(), mb_actions_, new_logp_);
    entropy_.setConstant(DiagGaussianEntropy(gaussian_->log_std()));
  } else {
    CategoricalLogSoftmax(dist, mb_log_softmax_);
    CategoricalLogProb(mb_log_softmax_, mb_actions_, new_logp_, "ppo.buffer.actions");
    CategoricalEntropy(mb_log_softmax_, entropy_);
  }
  const nn::ConstMatrixMap value = critic_.Forward(mb_obs_);  // V_φ(s)

  // The anchor (policy_anchor.h): ℓ = the old log-probs unless it replaces them; a penalty.
  ratio_logp_ = mb_old_logp_;
  const bool g = gaussian_.has_value();
  const int n = action_dim_;
  auto map = [](const float* data, Eigen::Index rows, Eigen::Index cols, bool present) {
    return present ? nn::ConstMatrixMap(data, rows, cols) : nn::ConstMatrixMap(nullptr, 0, 0);
  };
  auto mut_map = [](float* data, Eigen::Index rows, Eigen::Index cols, bool present) {
    return present ? nn::MatrixMap(data, rows, cols) : nn::MatrixMap(nullptr, 0, 0);
  };
  PolicyAnchorOutput anchor_out{
      .ratio_log_probs = nn::MatrixMap(ratio_logp_.data(), 1, m),
      .grad_mean = mut_map(anchor_grad_.data(), n, m, g),
      .grad_log_std = mut_map(anchor_log_std_grad_.data(), n, 1, g),
      .grad_logits = mut_map(anchor_grad_.data(), n, m, !g),
  };
  if (anchor != nullptr) {
    const PolicyAnchorInput in{
        .kind = kind_,
        .update = num_updates_,
        .epoch = epoch,
        .minibatch = minibatch,
        .indices = indices,
        .states = nn::ConstMatrixMap(mb_obs_.data(), obs_dim_, m),
        .actions = nn::ConstMatrixMap(mb_actions_.data(), mb_actions_.rows(), m),
        .old_log_probs = nn::ConstMatrixMap(mb_old_logp_.data(), 1, m),
        .log_probs = nn::ConstMatrixMap(new_logp_.data(), 1, m),
        .mean = map(dist.data(), n, m, g),
        .log_std = map(g ? gaussian_->log_std().data() : nullptr, n, 1, g),
        .logits = map(dist.data(), n, m, !g),
        .log_softmax = map(mb_log_softmax_.data(), n, m, !g),
    };
    anchor_grad_.setZero();
    anchor_log_std_grad_.setZero();
    anchor->Apply(in, anchor_out);
  }

  // Â: per-minibatch normalisation, std with n − 1 (torch's default), + 1e-8.
  float adv_shift = 0.0f, adv_scale = 1.0f;
  if (options_.norm_adv) {
    double mean = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) mean += mb_adv_(0, i);
    mean /= static_cast<double>(m);
    double ss = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) ss += (mb_adv_(0, i) - mean) * (mb_adv_(0, i) - mean);
    const double std = m > 1 ? std::sqrt(ss / static_cast<double>(m - 1)) : 0.0;
    adv_shift = static_cast<float>(mean);
    adv_scale = static_cast<float>(std + 1e-8);
  }

  const auto eps = static_cast<float>(options_.clip_coef);
  const auto lo = static_cast<float>(1.0 - options_.clip_coef);
  const auto hi = static_cast<float>(1.0 + options_.clip_coef);
  const auto inv_m = static_cast<float>(1.0 / static_cast<double>(m));
  const auto vf_half = static_cast<float>(0.5 * options_.vf_coef);
  const auto ent = static_cast<float>(options_.ent_coef);
  double sum_pg = 0.0, sum_v = 0.0, sum_h = 0.0, sum_kl = 0.0, sum_old_kl = 0.0;
  Eigen::Index clipped = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const float logratio = new_logp_(0, i) - ratio_logp_(0, i);  // log ρ
    const float ratio = std::exp(logratio);                      // ρ
    sum_kl += static_cast<double>((ratio - 1.0f) - logratio);    // (ρ − 1) − log ρ
    sum_old_kl += -static_cast<double>(logratio);
    if (std::abs(ratio - 1.0f) > eps) ++clipped;
    const float a = options_.norm_adv ? (mb_adv_(0, i) - adv_shift) / adv_scale : mb_adv_(0, i);
    // L_pg,i = max(−Â ρ, −Â clip(ρ, 1 − ε, 1 + ε)); ∂/∂ρ through the larger, half each at a tie
    const float clamped = std::clamp(ratio, lo, hi);
    const float pg1 = -a * ratio;
    const float pg2 = -a * clamped;
    const float d_pg2 = (ratio >= lo && ratio <= hi) ? -a : 0.0f;
    float d_ratio;
    if (pg1 > pg2)
      d_ratio = -a;
    else if (pg2 > pg1)
      d_ratio = d_pg2;
    else
      d_ratio = 0.5f * -a + 0.5f * d_pg2;
    sum_pg += static_cast<double>(std::max(pg1, pg2));
    // ∂L/∂log π = ∂L/∂ρ · ρ / M (0 for a constant ratio, policy_anchor.h (c))
    dlogp_(0, i) = anchor_out.ratio_constant ? 0.0f : d_ratio * ratio * inv_m;
    dentropy_(0, i) = -ent * inv_m;  // ∂(−c_ent mean H)/∂H_i
    sum_h += entropy_(0, i);
    // L_v: ½ mean of (V − R)², or of max((V − R)², (V_old + clip(V − V_old, ±ε) − R)²)
    const float v = value(0, i);
    const float r = mb_returns_(0, i);
    const float unclipped = (v - r) * (v - r);
    float dv = 2.0f * (v - r);
    if (options_.clip_vloss) {
      const float diff = v - mb_values_(0, i);
      const float v_clipped = mb_values_(0, i) + std::clamp(diff, -eps, eps);
      const float clipped_sq = (v_clipped - r) * (v_clipped - r);
      const float d_clipped = (diff >= -eps && diff <= eps) ? 2.0f * (v_clipped - r) : 0.0f;
      if (clipped_sq > unclipped)
        dv = d_clipped;
      else if (!(unclipped > clipped_sq))
        dv = 0.5f * dv + 0.5f * d_clipped;
      sum_v += static_cast<double>(std::max(unclipped, clipped_sq));
    } else {
      sum_v += static_cast<double>(unclipped);
    }
    dvalue_(0, i) = vf_half * dv * inv_m;  // c_v · ½ · ∂/∂V / M
  }

  // Back through the distribution into θ (and ℓ), with the anchor's penalty if active.
  if (gaussian_) {
    DiagGaussianBackward(dist, gaussian_->log_std(), mb_actions_, dlogp_, dentropy_, dist_grad_,
                         gaussian_->log_std_grad());
    if (anchor_out.penalty_active) {
      dist_grad_ += anchor_grad_;
      gaussian_->log_std_grad() += anchor_log_std_grad_.col(0);
    }
  } else {
    CategoricalBackward(mb_log_softmax_, entropy_, mb_actions_, dlogp_, dentropy_, dist_grad_);
    if (anchor_out.penalty_active) dist_grad_ += anchor_grad_;
  }
  actor().Backward(dist_grad_, nn::ParamGrad::kOverwrite);
  critic_.Backward(dvalue_, nn::ParamGrad::kOverwrite);

  PPOMinibatchLoss loss;
  const double md = static_cast<double>(m);
  loss.policy_loss = sum_pg / md;
  loss.value_loss = 0.5 * sum_v / md;
  loss.entropy = sum_h / md;
  loss.approx_kl = sum_kl / md;
  loss.old_approx_kl = sum_old_kl / md;
  loss.clipfrac = static_cast<double>(clipped) / md;
  loss.penalty = anchor_out.penalty_active ? anchor_out.penalty : 0.0;
  loss.loss = loss.policy_loss - options_.ent_coef * loss.entropy +
              options_.vf_coef * loss.value_loss + loss.penalty;
  return loss;
}

PPOMinibatchLoss PPO::MinibatchStep(const RolloutBuffer& buffer,
                                    std::span<const int> indices,
                                    PolicyAnchor* anchor,
                                    int epoch,
                                    int minibatch) {
  PPOMinibatchLoss l = ComputeMinibatchGradient(buffer, indices, anchor, epoch, minibatch);
  // One global ‖g‖ over actor, ℓ and critic (torch's clip_grad_norm_, nn/param_ops.h).
  double sum_sq =
      actor().grads().cast<double>().squaredNorm() + critic_.grads().cast<double>().squaredNorm();
  if (gaussian_) sum_sq += gaussian_->log_std_grad().cast<double>().squaredNorm();
  l.grad_norm = std::sqrt(sum_sq);
  if (options_.max_grad_norm > 0.0) {
    const double c = options_.max_grad_norm / (l.grad_norm + 1e-6);  // max_norm / (‖g‖ + 1e-6)
    if (c < 1.0) {
      const auto cf = static_cast<float>(c);  // g ← c g
      actor().grads() *= cf;
      critic_.grads() *= cf;
      if (gaussian_) gaussian_->log_std_grad() *= cf;
    }
  }
  actor_adam_.Step(actor());
  if (gaussian_) log_std_adam_.Step(gaussian_->log_std(), gaussian_->log_std_grad());
  critic_adam_.Step(critic_);
  return l;
}

PPOUpdateStats PPO::Update(RolloutBuffer& buffer, Rng& rng, PolicyAnchor* anchor) {
  if (buffer.num_steps() != options_.num_steps || buffer.num_envs() != options_.num_envs)
    ThrowInvalid("ppo.buffer.num_steps", "buffer of " + std::to_string(buffer.num_steps()) +
                                             " steps × " + std::to_string(buffer.num_envs()) +
                                             " envs, options say " +
                                             std::to_string(options_.num_steps) + " × " +
                                             std::to_string(options_.num_envs));
  if (buffer.obs_dim() != obs_dim_ || buffer.action_dim() != action_rows())
    ThrowInvalid("ppo.buffer.obs_dim", "buffer dimensions " + std::to_string(buffer.obs_dim()) +
                                           " / " + std::to_string(buffer.action_dim()) +
                                           ", this agent has " + std::to_string(obs_dim_) + " / " +
                                           std::to_string(action_rows()));
  buffer.ComputeAdvantages(options_.gamma, options_.gae_lambda);
  PPOUpdateStats stats;
  stats.update = ++num_updates_;
  stats.learning_rate = learning_rate();
  const int mb = options_.minibatch_size();
  double clipfrac_sum = 0.0;
  for (int epoch = 0; epoch < options_.update_epochs; ++epoch) {
    buffer.Shuffle(rng);
    for (int k = 0; k < options_.num_minibatches; ++k) {
      const std::span<const int> idx(buffer.indices().data() + static_cast<std::size_t>(k) * mb,
                                     static_cast<std::size_t>(mb));
      const PPOMinibatchLoss l = MinibatchStep(buffer, idx, anchor, epoch, k);
      clipfrac_sum += l.clipfrac;
      ++stats.minibatches;
      stats.policy_loss = l.policy_loss;
      stats.value_loss = l.value_loss;
      stats.entropy = l.entropy;
      stats.approx_kl = l.approx_kl;
      stats.old_approx_kl = l.old_approx_kl;
      stats.penalty = l.penalty;
      stats.grad_norm = l.grad_norm;
    }
    stats.epochs = epoch + 1;
    if (options_.target_kl && stats.approx_kl > *options_.target_kl) {
      stats.early_stopped = epoch + 1 < options_.update_epochs;
      break;
    }
  }
  stats.clipfrac = stats.minibatches > 0 ? clipfrac_sum / stats.minibatches : 0.0;
  // Explained variance 1 − Var(R − V)/Var(R) over the batch (CleanRL, before the update's V).
  const Eigen::Index n = buffer.size();
  double mr = 0.0, md = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    mr += buffer.returns()(0, i);
    md += static_cast<double>(buffer.returns()(0, i)) - buffer.values()(0, i);
  }
  mr /= static_cast<double>(n);
  md /= static_cast<double>(n);
  double var_r = 0.0, var_d = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double r = buffer.returns()(0, i);
    const double d = r - buffer.values()(0, i);
    var_r += (r - mr) * (r - mr);
    var_d += (d - md) * (d - md);
  }
  stats.explained_variance =
      var_r == 0.0 ? std::numeric_limits<double>::quiet_NaN() : 1.0 - var_d / var_r;
  return stats;
}

void PPO::Save(std::ostream& out) const {
  WriteRecordTag(out, kPpoMagic, kPpoVersion);
  nn::BinaryWriter w(out);
  w.U32(kind_ == PolicyKind::kDiagGaussian ? 0u : 1u);
  w.U32(static_cast<std::uint32_t>(obs_dim_));
  w.U32(static_cast<std::uint32_t>(action_dim_));
  w.I64(num_updates_);
  actor().Save(out);
  critic_.Save(out);
  const Eigen::VectorXf& ls = log_std();
  w.U64(static_cast<std::uint64_t>(ls.size()));
  w.F32s(ls.data(), static_cast<std::size_t>(ls.size()));
  for (const nn::Adam* adam : {&actor_adam_, &log_std_adam_, &critic_adam_}) adam->Save(out);
}

void PPO::Load(std::istream& in) {
  ReadRecordTag(in, kPpoMagic, kPpoVersion, "ppo");
  nn::BinaryReader r(in);
  r.ExpectU32(kind_ == PolicyKind::kDiagGaussian ? 0u : 1u, "ppo.kind", "agent");
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim_), "ppo.obs_dim", "agent");
  r.ExpectU32(static_cast<std::uint32_t>(action_dim_), "ppo.action_dim", "agent");
  const std::int64_t updates = r.I64("ppo.num_updates");
  if (updates < 0)
    ThrowInvalid("ppo.num_updates", "must be >= 0 (got " + std::to_string(updates) + ")");
  // Load into copies, then commit, so that an error leaves this agent as it was.
  nn::Mlp actor_copy = actor(), critic_copy = critic_;
  actor_copy.Load(in);
  critic_copy.Load(in);
  Eigen::VectorXf ls = log_std();
  r.ExpectU64(static_cast<std::uint64_t>(ls.size()), "ppo.log_std.size", "agent");
  r.F32s(ls.data(), static_cast<std::size_t>(ls.size()), "ppo.log_std");
  nn::Adam actor_adam = actor_adam_, log_std_adam = log_std_adam_, critic_adam = critic_adam_;
  for (nn::Adam* adam : {&actor_adam, &log_std_adam, &critic_adam}) adam->Load(in);
  actor().CopyParamsFrom(actor_copy);
  critic_.CopyParamsFrom(critic_copy);
  log_std() = ls;
  actor_adam_ = std::move(actor_adam);
  log_std_adam_ = std::move(log_std_adam);
  critic_adam_ = std::move(critic_adam);
  num_updates_ = updates;
}

}  // namespace mnemo::agents
