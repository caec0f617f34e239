// MAPPO's whole update, top to bottom (mappo.h has the equations; specs/mpe-mappo.md §B4–§B8).
#include "agents/mappo/mappo.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>
#include <tuple>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/param_ops.h"
#include "agents/nn/serialize.h"
#include "agents/ppo/categorical_policy.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

using Eigen::Index;

constexpr char kMappoMagic[] = "MNEMO-MA";
constexpr std::uint32_t kMappoVersion = 1;

void RequireAtLeast(std::int64_t v, std::int64_t lo, const std::string& field) {
  if (v < lo) ThrowInvalid(field, fmt::format("must be >= {} (got {})", lo, v));
}

MappoNetOptions NetOptions(int in, int out, const MAPPOOptions& o) {
  MappoNetOptions n;
  n.input_dim = in;
  n.hidden_size = o.hidden_size;
  n.hidden_layers = 1 + o.layer_n;
  n.output_dim = out;
  n.activation = o.activation;
  n.feature_norm = o.use_feature_normalization;
  n.recurrent = o.recurrent;
  return n;
}

const MAPPOOptions& Validated(const MAPPOOptions& o) {
  o.Validate();
  return o;
}

int ValidatedDim(int v, int lo, const char* field) {
  RequireAtLeast(v, lo, field);
  return v;
}

// Huber h(e) (δ > 0) or the square e² (huber off), and dh/de.
float ValueError(float e, bool huber, float delta) {
  if (!huber) return e * e;
  const float a = std::abs(e);
  return a <= delta ? 0.5f * e * e : delta * (a - 0.5f * delta);  // e²/2, or δ(|e| − δ/2)
}
float ValueErrorGrad(float e, bool huber, float delta) {
  if (!huber) return 2.0f * e;
  if (std::abs(e) <= delta) return e;
  return e > 0.0f ? delta : -delta;
}

// torch's clip_grad_norm_ on one network: ‖g‖ before clipping.
double ClipNorm(MappoNet& net, double max_norm) {
  if (max_norm <= 0.0) return std::sqrt(net.grads().cast<double>().squaredNorm());
  return nn::ClipGradNorm(net.grads(), max_norm);
}

}  // namespace

// ---- options -----------------------------------------------------------------------------------

MAPPOOptions MAPPOOptions::Spread() {
  return MAPPOOptions{};  // every member default is the Spread script's (mappo.h)
}

MAPPOOptions MAPPOOptions::ConfigDefaults() {
  MAPPOOptions o;
  o.n_rollout_threads = 32;                 // --n_rollout_threads
  o.episode_length = 200;                   // --episode_length
  o.ppo_epoch = 15;                         // --ppo_epoch
  o.actor_optimizer.learning_rate = 5e-4;   // --lr
  o.critic_optimizer.learning_rate = 5e-4;  // --critic_lr
  o.activation = nn::Activation::kRelu;     // --use_ReLU (store_false, default true)
  return o;
}

void MAPPOOptions::Validate(std::string_view field) const {
  const std::string f(field);
  RequireAtLeast(data_chunk_length, 1, f + ".data_chunk_length");
  RequireAtLeast(n_rollout_threads, 1, f + ".n_rollout_threads");
  RequireAtLeast(episode_length, 1, f + ".episode_length");
  RequireAtLeast(ppo_epoch, 1, f + ".ppo_epoch");
  RequireAtLeast(num_mini_batch, 1, f + ".num_mini_batch");
  if (std::int64_t{n_rollout_threads} * episode_length > std::numeric_limits<int>::max() / 64)
    ThrowInvalid(f + ".n_rollout_threads",
                 fmt::format("n_rollout_threads × episode_length = {} is too large",
                             std::int64_t{n_rollout_threads} * episode_length));
  RequirePositive(clip_param, f + ".clip_param");
  RequireNonNegative(entropy_coef, f + ".entropy_coef");
  RequireNonNegative(value_loss_coef, f + ".value_loss_coef");
  RequireNonNegative(max_grad_norm, f + ".max_grad_norm");
  RequireInRange(gamma, 0.0, 1.0, f + ".gamma");
  RequireInRange(gae_lambda, 0.0, 1.0, f + ".gae_lambda");
  RequirePositive(huber_delta, f + ".huber_delta");
  value_norm.Validate(f + ".value_norm");
  actor_optimizer.Validate(f + ".actor_optimizer");
  critic_optimizer.Validate(f + ".critic_optimizer");
  RequireAtLeast(hidden_size, 1, f + ".hidden_size");
  RequireAtLeast(layer_n, 0, f + ".layer_n");
  RequireNonNegative(actor_output_gain, f + ".actor_output_gain");
  RequireNonNegative(critic_output_gain, f + ".critic_output_gain");
}

void MAPPOOptions::ValidateBatching(int num_agents, std::string_view field) const {
  const std::string f(field);
  if (recurrent) {
    const ChunkLayout layout = chunk_layout(num_agents);
    layout.Validate(field);  // names <field>.data_chunk_length
    if (num_mini_batch > layout.num_chunks())
      ThrowInvalid(f + ".num_mini_batch",
                   fmt::format("must be at most the number of chunks, episode_length × "
                               "n_rollout_threads × agents / data_chunk_length = {} (got {})",
                               layout.num_chunks(), num_mini_batch));
  } else if (batch_size(num_agents) % num_mini_batch != 0) {
    ThrowInvalid(
        f + ".num_mini_batch",
        fmt::format("must divide episode_length × n_rollout_threads × agents = {} (got {})",
                    batch_size(num_agents), num_mini_batch));
  }
}

// ---- the buffer --------------------------------------------------------------------------------

MappoBuffer::MappoBuffer(int episode_length,
                         int num_envs,
                         int num_agents,
                         int obs_dim,
                         int share_obs_dim,
                         int hidden_dim)
    : t_(episode_length), e_(num_envs), n_(num_agents) {
  MNEMO_CHECK(t_ >= 1 && e_ >= 1 && n_ >= 1 && obs_dim >= 1 && share_obs_dim >= 1 &&
              hidden_dim >= 0);
  const Index step = Index{e_} * n_;
  const Index slots = (t_ + 1) * step, rollout = t_ * step;
  obs_.setZero(obs_dim, slots);
  share_obs_.setZero(share_obs_dim, slots);
  values_.setZero(1, slots);
  masks_.setOnes(1, slots);  // mask init 1 (§B3)
  actions_.setZero(1, rollout);
  log_probs_.setZero(1, rollout);
  rewards_.setZero(1, rollout);
  returns_.setZero(1, rollout);
  advantages_.setZero(1, rollout);
  actor_hidden_.setZero(hidden_dim, hidden_dim > 0 ? slots : 0);
  critic_hidden_.setZero(hidden_dim, hidden_dim > 0 ? slots : 0);
}

void MappoBuffer::AfterUpdate() {
  obs(0) = obs(t_);
  share_obs(0) = share_obs(t_);
  masks(0) = masks(t_);
  if (hidden_dim() > 0) {
    actor_hidden(0) = actor_hidden(t_);
    critic_hidden(0) = critic_hidden(t_);
  }
}

// ---- the agent ---------------------------------------------------------------------------------

MAPPO::MAPPO(int obs_dim,
             int share_obs_dim,
             int num_actions,
             int num_agents,
             MAPPOOptions options,
             Rng& init_rng)
    : options_(Validated(options)),
      obs_dim_(ValidatedDim(obs_dim, 1, "mappo.obs_dim")),
      num_actions_(ValidatedDim(num_actions, 2, "mappo.num_actions")),
      num_agents_(ValidatedDim(num_agents, 1, "mappo.num_agents")),
      actor_(NetOptions(obs_dim, num_actions, options_)),
      critic_(NetOptions(options_.use_centralized_v
                             ? ValidatedDim(share_obs_dim, 1, "mappo.share_obs_dim")
                             : obs_dim,
                         1,
                         options_)),
      actor_adam_(actor_.num_params(), options_.actor_optimizer),
      critic_adam_(critic_.num_params(), options_.critic_optimizer),
      value_norm_(options_.value_norm) {
  batch_ = options_.batch_size(num_agents_);
  options_.ValidateBatching(num_agents_);
  if (options_.recurrent) {
    // B7: chunks of L steps in (thread, agent, time) order
    layout_ = options_.chunk_layout(num_agents_);
    chunks_per_minibatch_ = static_cast<int>(ChunkMiniBatchSize(layout_, options_.num_mini_batch));
    minibatch_ = chunks_per_minibatch_ * options_.data_chunk_length;
  } else {
    minibatch_ = batch_ / options_.num_mini_batch;
  }
  // rMAPPOPolicy builds the actor, then the critic; hidden gain from the activation (§B2).
  const double gain = ActivationGain(options_.activation);
  actor_.InitOrthogonal(gain, options_.actor_output_gain, init_rng);
  critic_.InitOrthogonal(gain, options_.critic_output_gain, init_rng);

  permutation_.resize(static_cast<std::size_t>(batch_));
  const Index m = minibatch_;
  mb_obs_.setZero(obs_dim_, m);
  mb_cin_.setZero(critic_.input_dim(), m);
  for (Eigen::MatrixXf* w :
       {&mb_actions_, &mb_old_logp_, &mb_adv_, &mb_returns_, &mb_values_, &mb_targets_, &new_logp_,
        &entropy_, &ratio_logp_, &dlogp_, &dentropy_, &dvalue_})
    w->setZero(1, m);
  log_softmax_.setZero(num_actions_, m);
  dlogits_.setZero(num_actions_, m);
  anchor_grad_.setZero(num_actions_, m);
  const Index acting = Index{options_.n_rollout_threads} * num_agents_;
  act_log_softmax_.setZero(num_actions_, acting);
  if (options_.recurrent) {
    const int h = options_.hidden_size, k = chunks_per_minibatch_, l = options_.data_chunk_length;
    mb_columns_.resize(static_cast<std::size_t>(m));
    permutation_.resize(static_cast<std::size_t>(layout_.num_chunks()));
    mb_masks_.setZero(l, k);
    mb_actor_h0_.setZero(h, k);
    mb_critic_h0_.setZero(h, k);
    rollout_masks_.setZero(1, batch_);
    // Both networks at every shape they will see (the GRU's workspaces grow per T·B and the
    // Gemm's per shape): the chunks (L × K), the acting batch and the rollout (T = 1).
    for (MappoNet* net : {&actor_, &critic_}) {
      const auto run = [&](Index steps, Index rows) {
        net->Forward(Eigen::MatrixXf::Zero(net->input_dim(), steps * rows),
                     Eigen::MatrixXf::Zero(h, rows), Eigen::MatrixXf::Ones(steps, rows));
        net->Backward(Eigen::MatrixXf::Zero(net->output_dim(), steps * rows));
      };
      run(l, k);
      run(1, batch_);
      run(1, acting);
      net->grads().setZero();
    }
    return;
  }
  // Both networks forward and backward at the mini-batch size (the largest), so that their
  // workspaces reach their final sizes here.
  for (MappoNet* net : {&actor_, &critic_}) {
    net->Forward(Eigen::MatrixXf::Zero(net->input_dim(), std::max<Index>(m, acting)));
    net->Backward(Eigen::MatrixXf::Zero(net->output_dim(), std::max<Index>(m, acting)));
    net->grads().setZero();
  }
}

MappoBuffer MAPPO::MakeBuffer() const {
  return MappoBuffer(options_.episode_length, options_.n_rollout_threads, num_agents_, obs_dim_,
                     options_.use_centralized_v ? critic_.input_dim() : obs_dim_,
                     options_.recurrent ? options_.hidden_size : 0);
}

void MAPPO::Act(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                Rng& rng,
                Eigen::Ref<Eigen::MatrixXf> actions,
                Eigen::Ref<Eigen::MatrixXf> log_probs) {
  const Index b = obs.cols();
  if (actions.rows() != 1 || actions.cols() != b || log_probs.rows() != 1 || log_probs.cols() != b)
    ThrowInvalid("mappo.act", "actions and log_probs must be 1 × B for B observations");
  const nn::ConstMatrixMap logits = actor_.Forward(obs);
  if (act_log_softmax_.cols() != b) act_log_softmax_.resize(num_actions_, b);
  CategoricalLogSoftmax(logits, act_log_softmax_);
  CategoricalSample(act_log_softmax_, rng, actions);  // inverse CDF, one uniform per column
  CategoricalLogProb(act_log_softmax_, actions, log_probs, "mappo.actions");
}

void MAPPO::ActDeterministic(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                             Eigen::Ref<Eigen::MatrixXf> actions) {
  const nn::ConstMatrixMap logits = actor_.Forward(obs);
  if (actions.rows() != 1 || actions.cols() != obs.cols())
    ThrowInvalid("mappo.act_deterministic", "actions must be 1 × B for B observations");
  for (Index j = 0; j < obs.cols(); ++j)
    actions(0, j) = static_cast<float>(CategoricalArgmax(logits.col(j)));
}

void MAPPO::Values(const Eigen::Ref<const Eigen::MatrixXf>& critic_input,
                   Eigen::Ref<Eigen::MatrixXf> values) {
  if (values.rows() != 1 || values.cols() != critic_input.cols())
    ThrowInvalid("mappo.values", "must be 1 × B for B critic inputs");
  values = critic_.Forward(critic_input);
}

namespace {

void CheckRecurrentStep(bool recurrent,
                        Index b,
                        int h,
                        const Eigen::Ref<const Eigen::MatrixXf>& hidden,
                        const Eigen::Ref<const Eigen::MatrixXf>& masks,
                        const Eigen::Ref<Eigen::MatrixXf>& next_hidden,
                        const char* what) {
  if (!recurrent)
    ThrowInvalid(
        "mappo.recurrent",
        fmt::format("{} with hidden states needs the recurrent variant (got false)", what));
  if (hidden.rows() != h || hidden.cols() != b || masks.rows() != 1 || masks.cols() != b ||
      (next_hidden.cols() != 0 && (next_hidden.rows() != h || next_hidden.cols() != b)))
    ThrowInvalid(std::string("mappo.") + what,
                 fmt::format("hidden {}x{}, masks {}x{}, next_hidden {}x{}; expected {}x{}, 1x{}, "
                             "{}x{} (or no columns)",
                             hidden.rows(), hidden.cols(), masks.rows(), masks.cols(),
                             next_hidden.rows(), next_hidden.cols(), h, b, b, h, b));
}

}  // namespace

void MAPPO::Act(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                const Eigen::Ref<const Eigen::MatrixXf>& hidden,
                const Eigen::Ref<const Eigen::MatrixXf>& masks,
                Rng& rng,
                Eigen::Ref<Eigen::MatrixXf> actions,
                Eigen::Ref<Eigen::MatrixXf> log_probs,
                Eigen::Ref<Eigen::MatrixXf> next_hidden) {
  const Index b = obs.cols();
  CheckRecurrentStep(options_.recurrent, b, options_.hidden_size, hidden, masks, next_hidden,
                     "act");
  if (actions.rows() != 1 || actions.cols() != b || log_probs.rows() != 1 || log_probs.cols() != b)
    ThrowInvalid("mappo.act", "actions and log_probs must be 1 × B for B observations");
  const nn::ConstMatrixMap logits = actor_.Forward(obs, hidden, masks);  // one GRU step
  if (next_hidden.cols() != 0) next_hidden = actor_.final_state();
  if (act_log_softmax_.cols() != b) act_log_softmax_.resize(num_actions_, b);
  CategoricalLogSoftmax(logits, act_log_softmax_);
  CategoricalSample(act_log_softmax_, rng, actions);  // inverse CDF, one uniform per column
  CategoricalLogProb(act_log_softmax_, actions, log_probs, "mappo.actions");
}

void MAPPO::ActDeterministic(const Eigen::Ref<const Eigen::MatrixXf>& obs,
                             const Eigen::Ref<const Eigen::MatrixXf>& hidden,
                             const Eigen::Ref<const Eigen::MatrixXf>& masks,
                             Eigen::Ref<Eigen::MatrixXf> actions,
                             Eigen::Ref<Eigen::MatrixXf> next_hidden) {
  CheckRecurrentStep(options_.recurrent, obs.cols(), options_.hidden_size, hidden, masks,
                     next_hidden, "act_deterministic");
  if (actions.rows() != 1 || actions.cols() != obs.cols())
    ThrowInvalid("mappo.act_deterministic", "actions must be 1 × B for B observations");
  const nn::ConstMatrixMap logits = actor_.Forward(obs, hidden, masks);
  if (next_hidden.cols() != 0) next_hidden = actor_.final_state();
  for (Index j = 0; j < obs.cols(); ++j)
    actions(0, j) = static_cast<float>(CategoricalArgmax(logits.col(j)));
}

void MAPPO::Values(const Eigen::Ref<const Eigen::MatrixXf>& critic_input,
                   const Eigen::Ref<const Eigen::MatrixXf>& hidden,
                   const Eigen::Ref<const Eigen::MatrixXf>& masks,
                   Eigen::Ref<Eigen::MatrixXf> values,
                   Eigen::Ref<Eigen::MatrixXf> next_hidden) {
  CheckRecurrentStep(options_.recurrent, critic_input.cols(), options_.hidden_size, hidden, masks,
                     next_hidden, "values");
  if (values.rows() != 1 || values.cols() != critic_input.cols())
    ThrowInvalid("mappo.values", "must be 1 × B for B critic inputs");
  values = critic_.Forward(critic_input, hidden, masks);
  if (next_hidden.cols() != 0) next_hidden = critic_.final_state();
}

nn::ConstMatrixMap MAPPO::RolloutLogits(const MappoBuffer& buffer) {
  if (!options_.recurrent) return actor_.Forward(buffer.rollout_obs());
  const Index n = buffer.size();
  MNEMO_CHECK(n == batch_ && buffer.hidden_dim() == options_.hidden_size);
  rollout_masks_ = buffer.masks().leftCols(n);
  // one GRU step from every stored state: T = 1, B = T·E·N
  return actor_.Forward(buffer.rollout_obs(),
                        nn::ConstMatrixMap(buffer.actor_hidden().data(), options_.hidden_size, n),
                        rollout_masks_);
}

std::pair<double, double> MAPPO::ComputeReturnsAndAdvantages(MappoBuffer& buffer) const {
  const int t_max = buffer.num_steps(), cols = buffer.columns_per_step();
  const auto gamma = static_cast<float>(options_.gamma);
  const auto gl = static_cast<float>(options_.gamma * options_.gae_lambda);
  const bool vn = options_.use_valuenorm;
  auto dn = [&](float v) { return vn ? value_norm_.Denormalize(v) : v; };  // dn(·)
  Eigen::MatrixXf& ret = buffer.mutable_returns();
  Eigen::MatrixXf& adv = buffer.mutable_advantages();
  const Eigen::MatrixXf& values = buffer.values();
  const Eigen::MatrixXf& masks = buffer.masks();
  const Eigen::MatrixXf& rewards = buffer.rewards();
  for (int c = 0; c < cols; ++c) {
    float gae = 0.0f;
    for (int t = t_max - 1; t >= 0; --t) {
      const Index j = Index{t} * cols + c, next = j + cols;
      const float v = dn(values(0, j));
      // δ_t = r_t + γ dn(V_{t+1}) mask_{t+1} − dn(V_t)
      const float delta = rewards(0, j) + gamma * dn(values(0, next)) * masks(0, next) - v;
      gae = delta + gl * masks(0, next) * gae;  // gae ← δ_t + γλ mask_{t+1} gae
      ret(0, j) = gae + v;                      // ret_t = gae + dn(V_t)
      adv(0, j) = ret(0, j) - v;                // A = ret − dn(V)  (§B6)
    }
  }
  // A ← (A − mean)/(std + 1e-5), population std over the whole buffer
  const Index n = buffer.size();
  double mean = 0.0;
  for (Index j = 0; j < n; ++j) mean += adv(0, j);
  mean /= static_cast<double>(n);
  double ss = 0.0;
  for (Index j = 0; j < n; ++j) ss += (adv(0, j) - mean) * (adv(0, j) - mean);
  const double std = std::sqrt(ss / static_cast<double>(n));
  const auto fm = static_cast<float>(mean), fs = static_cast<float>(std + 1e-5);
  for (Index j = 0; j < n; ++j) adv(0, j) = (adv(0, j) - fm) / fs;
  return {mean, std};
}

void MAPPO::Gather(const MappoBuffer& buffer, std::span<const int> indices) {
  const auto m = static_cast<Index>(indices.size());
  MNEMO_CHECK(m == mb_obs_.cols());
  const Eigen::MatrixXf& cin = options_.use_centralized_v ? buffer.share_obs() : buffer.obs();
  for (Index c = 0; c < m; ++c) {
    const int k = indices[static_cast<std::size_t>(c)];
    if (k < 0 || k >= buffer.size())
      ThrowInvalid("mappo.minibatch.indices",
                   fmt::format("entry {} is {}, outside [0, {})", c, k, buffer.size()));
    mb_obs_.col(c) = buffer.obs().col(k);
    mb_cin_.col(c) = cin.col(k);
    mb_actions_(0, c) = buffer.actions()(0, k);
    mb_old_logp_(0, c) = buffer.log_probs()(0, k);
    mb_adv_(0, c) = buffer.advantages()(0, k);
    mb_returns_(0, c) = buffer.returns()(0, k);
    mb_values_(0, c) = buffer.values()(0, k);
  }
}

void MAPPO::GatherChunks(const MappoBuffer& buffer, std::span<const int> chunks) {
  MNEMO_CHECK(static_cast<int>(chunks.size()) == chunks_per_minibatch_);
  const Eigen::MatrixXf& cin = options_.use_centralized_v ? buffer.share_obs() : buffer.obs();
  GatherChunkSteps(layout_, chunks, buffer.obs(), mb_obs_, "mappo.buffer.obs");
  GatherChunkSteps(layout_, chunks, cin, mb_cin_, "mappo.buffer.critic_input");
  GatherChunkSteps(layout_, chunks, buffer.actions(), mb_actions_, "mappo.buffer.actions");
  GatherChunkSteps(layout_, chunks, buffer.log_probs(), mb_old_logp_, "mappo.buffer.log_probs");
  GatherChunkSteps(layout_, chunks, buffer.advantages(), mb_adv_, "mappo.buffer.advantages");
  GatherChunkSteps(layout_, chunks, buffer.returns(), mb_returns_, "mappo.buffer.returns");
  GatherChunkSteps(layout_, chunks, buffer.values(), mb_values_, "mappo.buffer.values");
  GatherChunkMasks(layout_, chunks, buffer.masks(), mb_masks_, "mappo.buffer.masks");
  GatherChunkInitialStates(layout_, chunks, buffer.actor_hidden(), mb_actor_h0_,
                           "mappo.buffer.actor_hidden");
  GatherChunkInitialStates(layout_, chunks, buffer.critic_hidden(), mb_critic_h0_,
                           "mappo.buffer.critic_hidden");
  const auto k = static_cast<Index>(chunks.size());
  for (int s = 0; s < options_.data_chunk_length; ++s)
    for (Index c = 0; c < k; ++c)
      mb_columns_[static_cast<std::size_t>(s * k + c)] = static_cast<int>(
          layout_.RolloutColumn(layout_.FlatStart(chunks[static_cast<std::size_t>(c)]) + s));
}

void MAPPO::GatherMinibatch(const MappoBuffer& buffer, std::span<const int> indices) {
  if (options_.recurrent)
    GatherChunks(buffer, indices);
  else
    Gather(buffer, indices);
}

std::span<const int> MAPPO::SampleIndices(std::span<const int> indices) const {
  if (!options_.recurrent) return indices;
  return {mb_columns_.data(), mb_columns_.size()};
}

void MAPPO::ActorGradient(std::span<const int> indices,
                          PolicyAnchor* anchor,
                          int epoch,
                          int minibatch,
                          MinibatchResult& r) {
  const Index m = mb_obs_.cols();
  const int n = num_actions_;
  // log π_θ(a|o), H at the mini-batch (one forward pass of the shared actor)
  const nn::ConstMatrixMap logits = options_.recurrent
                                        ? actor_.Forward(mb_obs_, mb_actor_h0_, mb_masks_)
                                        : actor_.Forward(mb_obs_);
  CategoricalLogSoftmax(logits, log_softmax_);
  CategoricalLogProb(log_softmax_, mb_actions_, new_logp_, "mappo.buffer.actions");
  CategoricalEntropy(log_softmax_, entropy_);

  // The anchor (policy_anchor.h): ℓ = the old log-probs unless it replaces them; a penalty.
  ratio_logp_ = mb_old_logp_;
  PolicyAnchorOutput out{
      .ratio_log_probs = nn::MatrixMap(ratio_logp_.data(), 1, m),
      .grad_logits = nn::MatrixMap(anchor_grad_.data(), n, m),
  };
  if (anchor != nullptr) {
    const PolicyAnchorInput in{
        .kind = PolicyKind::kCategorical,
        .update = num_updates_,
        .epoch = epoch,
        .minibatch = minibatch,
        .indices = indices,
        .states = nn::ConstMatrixMap(mb_obs_.data(), obs_dim_, m),
        .actions = nn::ConstMatrixMap(mb_actions_.data(), 1, m),
        .old_log_probs = nn::ConstMatrixMap(mb_old_logp_.data(), 1, m),
        .log_probs = nn::ConstMatrixMap(new_logp_.data(), 1, m),
        .logits = logits,
        .log_softmax = nn::ConstMatrixMap(log_softmax_.data(), n, m),
    };
    anchor_grad_.setZero();
    anchor->Apply(in, out);
  }

  const auto eps = static_cast<float>(options_.clip_param);
  const float lo = 1.0f - eps, hi = 1.0f + eps;
  const auto inv_m = static_cast<float>(1.0 / static_cast<double>(m));
  const auto ent = static_cast<float>(options_.entropy_coef);
  double sum_pg = 0.0, sum_h = 0.0, sum_ratio = 0.0;
  Index clipped = 0;
  for (Index i = 0; i < m; ++i) {
    const float ratio = std::exp(new_logp_(0, i) - ratio_logp_(0, i));  // ρ
    const float a = mb_adv_(0, i);
    // min(ρ A, clip(ρ) A); ∂/∂ρ through the smaller, half each at a tie
    const float s1 = ratio * a, s2 = std::clamp(ratio, lo, hi) * a;
    const float d2 = (ratio >= lo && ratio <= hi) ? a : 0.0f;
    const float d_ratio = s1 < s2 ? a : s2 < s1 ? d2 : 0.5f * a + 0.5f * d2;
    sum_pg += -static_cast<double>(std::min(s1, s2));  // L_π = −mean min(…)
    sum_ratio += ratio;
    sum_h += entropy_(0, i);
    if (std::abs(ratio - 1.0f) > eps) ++clipped;
    // ∂L/∂log π = −∂min/∂ρ · ρ / M (0 for a constant ratio, policy_anchor.h (c))
    dlogp_(0, i) = out.ratio_constant ? 0.0f : -d_ratio * ratio * inv_m;
    dentropy_(0, i) = -ent * inv_m;  // ∂(−c_ent mean H)/∂H_i
  }
  CategoricalBackward(log_softmax_, entropy_, mb_actions_, dlogp_, dentropy_, dlogits_);
  if (out.penalty_active) dlogits_ += anchor_grad_;
  actor_.Backward(dlogits_);
  const double md = static_cast<double>(m);
  r.policy_loss = sum_pg / md;
  r.entropy = sum_h / md;
  r.ratio = sum_ratio / md;
  r.clipfrac = static_cast<double>(clipped) / md;
  r.penalty = out.penalty_active ? out.penalty : 0.0;
}

void MAPPO::CriticGradient(const Eigen::Ref<const Eigen::MatrixXf>& targets, MinibatchResult& r) {
  const Index m = mb_cin_.cols();
  const nn::ConstMatrixMap value =  // V_new (normalised units)
      options_.recurrent ? critic_.Forward(mb_cin_, mb_critic_h0_, mb_masks_)
                         : critic_.Forward(mb_cin_);
  const auto eps = static_cast<float>(options_.clip_param);
  const auto delta = static_cast<float>(options_.huber_delta);
  const bool huber = options_.use_huber_loss;
  const auto scale = static_cast<float>(options_.value_loss_coef / static_cast<double>(m));
  double sum_v = 0.0;
  for (Index i = 0; i < m; ++i) {
    const float v = value(0, i), v_old = mb_values_(0, i), y = targets(0, i);
    const float e_orig = y - v;  // y − V_new
    const float h_orig = ValueError(e_orig, huber, delta);
    // ∂h(y − V)/∂V = −h'(e)
    float dv = -ValueErrorGrad(e_orig, huber, delta);
    float loss = h_orig;
    if (options_.use_clipped_value_loss) {
      const float diff = v - v_old;
      const float v_clip = v_old + std::clamp(diff, -eps, eps);  // V_clip
      const float e_clip = y - v_clip;
      const float h_clip = ValueError(e_clip, huber, delta);
      // ∂V_clip/∂V = 1 inside the closed interval, else 0
      const float dv_clip =
          (diff >= -eps && diff <= eps) ? -ValueErrorGrad(e_clip, huber, delta) : 0.0f;
      if (h_clip > h_orig)
        dv = dv_clip;
      else if (!(h_orig > h_clip))
        dv = 0.5f * dv + 0.5f * dv_clip;  // tie: half each (torch.max)
      loss = std::max(h_orig, h_clip);
    }
    sum_v += loss;
    dvalue_(0, i) = scale * dv;  // c_v ∂/∂V of mean(·)
  }
  critic_.Backward(dvalue_);
  r.value_loss = sum_v / static_cast<double>(m);
}

MAPPO::MinibatchResult MAPPO::ComputeMinibatchGradients(
    const MappoBuffer& buffer,
    std::span<const int> indices,
    const Eigen::Ref<const Eigen::MatrixXf>& targets,
    PolicyAnchor* anchor,
    int epoch,
    int minibatch) {
  const int want = options_.recurrent ? chunks_per_minibatch_ : minibatch_;
  if (static_cast<int>(indices.size()) != want || targets.cols() != minibatch_ ||
      targets.rows() != 1)
    ThrowInvalid("mappo.minibatch",
                 fmt::format("needs {} {} and 1 × {} targets (got {} and {}×{})", want,
                             options_.recurrent ? "chunks" : "indices", minibatch_, indices.size(),
                             targets.rows(), targets.cols()));
  MinibatchResult r;
  GatherMinibatch(buffer, indices);
  ActorGradient(SampleIndices(indices), anchor, epoch, minibatch, r);
  CriticGradient(targets, r);
  return r;
}

MAPPO::MinibatchResult MAPPO::MinibatchStep(const MappoBuffer& buffer,
                                            std::span<const int> indices,
                                            PolicyAnchor* anchor,
                                            int epoch,
                                            int minibatch) {
  MinibatchResult r;
  GatherMinibatch(buffer, indices);
  // 1. the actor: gradient, clip, Adam step
  ActorGradient(SampleIndices(indices), anchor, epoch, minibatch, r);
  r.actor_grad_norm = ClipNorm(actor_, options_.max_grad_norm);
  actor_adam_.Step(actor_.params(), actor_.grads());
  // 2. ValueNorm.update(returns), then y = normalise(ret)
  if (options_.use_valuenorm) {
    value_norm_.Update(mb_returns_);
    const float mu = value_norm_.mean(), sigma = value_norm_.stddev();
    for (Index i = 0; i < mb_returns_.cols(); ++i)
      mb_targets_(0, i) = (mb_returns_(0, i) - mu) / sigma;
  } else {
    mb_targets_ = mb_returns_;
  }
  // 3. the critic: gradient, clip, Adam step
  CriticGradient(mb_targets_, r);
  r.critic_grad_norm = ClipNorm(critic_, options_.max_grad_norm);
  critic_adam_.Step(critic_.params(), critic_.grads());
  return r;
}

MappoUpdateStats MAPPO::Update(MappoBuffer& buffer, Rng& rng, PolicyAnchor* anchor) {
  if (buffer.num_steps() != options_.episode_length ||
      buffer.num_envs() != options_.n_rollout_threads || buffer.num_agents() != num_agents_ ||
      buffer.obs().rows() != obs_dim_)
    ThrowInvalid(
        "mappo.buffer",
        fmt::format("has {} steps × {} envs × {} agents of obs_dim {}, the agent {} × {} "
                    "× {} of {}",
                    buffer.num_steps(), buffer.num_envs(), buffer.num_agents(), buffer.obs().rows(),
                    options_.episode_length, options_.n_rollout_threads, num_agents_, obs_dim_));
  MappoUpdateStats s;
  std::tie(s.advantage_mean, s.advantage_std) = ComputeReturnsAndAdvantages(buffer);
  s.update = ++num_updates_;
  const std::int64_t vn_before = value_norm_.updates();
  if (options_.recurrent && buffer.hidden_dim() != options_.hidden_size)
    ThrowInvalid("mappo.buffer",
                 fmt::format("has hidden states of {} rows, the recurrent agent needs {}",
                             buffer.hidden_dim(), options_.hidden_size));
  // what one mini-batch takes from the permutation: M rows, or K chunks (recurrent)
  const int per_minibatch = options_.recurrent ? chunks_per_minibatch_ : minibatch_;
  for (int epoch = 0; epoch < options_.ppo_epoch; ++epoch) {
    if (options_.recurrent) {
      // a fresh permutation of the chunks (B7)
      ShuffleChunks(layout_, options_.num_mini_batch, rng, permutation_);
    } else {
      // a fresh permutation of the T·E·N rows (Fisher–Yates)
      for (int i = 0; i < batch_; ++i) permutation_[static_cast<std::size_t>(i)] = i;
      for (int i = batch_ - 1; i > 0; --i)
        std::swap(permutation_[static_cast<std::size_t>(i)],
                  permutation_[rng.Below(static_cast<std::uint64_t>(i) + 1)]);
    }
    for (int k = 0; k < options_.num_mini_batch; ++k) {
      const std::span<const int> idx(
          permutation_.data() + static_cast<std::size_t>(k) * per_minibatch,
          static_cast<std::size_t>(per_minibatch));
      const MinibatchResult r = MinibatchStep(buffer, idx, anchor, epoch, k);
      s.policy_loss += r.policy_loss;
      s.value_loss += r.value_loss;
      s.entropy += r.entropy;
      s.ratio += r.ratio;
      s.actor_grad_norm += r.actor_grad_norm;
      s.critic_grad_norm += r.critic_grad_norm;
      s.penalty += r.penalty;
      s.clipfrac += r.clipfrac;
      ++s.actor_steps;
      ++s.critic_steps;
    }
  }
  const double steps = s.actor_steps;
  for (double* x : {&s.policy_loss, &s.value_loss, &s.entropy, &s.ratio, &s.actor_grad_norm,
                    &s.critic_grad_norm, &s.penalty, &s.clipfrac})
    *x /= steps;
  s.value_norm_updates = static_cast<int>(value_norm_.updates() - vn_before);
  return s;
}

void MAPPO::Save(std::ostream& out) const {
  WriteRecordTag(out, kMappoMagic, kMappoVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(obs_dim_));
  w.U32(static_cast<std::uint32_t>(critic_.input_dim()));
  w.U32(static_cast<std::uint32_t>(num_actions_));
  w.U32(static_cast<std::uint32_t>(num_agents_));
  w.I64(num_updates_);
  actor_.Save(out);
  critic_.Save(out);
  actor_adam_.Save(out);
  critic_adam_.Save(out);
  value_norm_.Save(out);
}

void MAPPO::Load(std::istream& in) {
  ReadRecordTag(in, kMappoMagic, kMappoVersion, "mappo");
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim_), "mappo.obs_dim", "agent");
  r.ExpectU32(static_cast<std::uint32_t>(critic_.input_dim()), "mappo.critic_input_dim", "agent");
  r.ExpectU32(static_cast<std::uint32_t>(num_actions_), "mappo.num_actions", "agent");
  r.ExpectU32(static_cast<std::uint32_t>(num_agents_), "mappo.num_agents", "agent");
  const std::int64_t updates = r.I64("mappo.num_updates");
  if (updates < 0) ThrowInvalid("mappo.num_updates", fmt::format("must be >= 0 (got {})", updates));
  MappoNet actor = actor_, critic = critic_;
  actor.Load(in);
  critic.Load(in);
  nn::Adam actor_adam = actor_adam_, critic_adam = critic_adam_;
  actor_adam.Load(in);
  critic_adam.Load(in);
  ValueNorm vn = value_norm_;
  vn.Load(in);
  actor_.params() = actor.params();
  critic_.params() = critic.params();
  actor_adam_ = std::move(actor_adam);
  critic_adam_ = std::move(critic_adam);
  value_norm_ = vn;
  num_updates_ = updates;
}

}  // namespace mnemo::agents
