#include "agents/mnemo/mnemo_g.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>

#include "agents/buffers/record_tag.h"
#include "agents/mnemo/batched_fusion.h"
#include "agents/mnemo/float_checks.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

using Eigen::Index;

constexpr char kMnemoGMagic[] = "MNEMO-MG";
constexpr std::uint32_t kMnemoGVersion = 1;

void RequireColumns(Index got, Index expected, std::string_view what, std::string_view field) {
  if (got != expected)
    ThrowInvalid(field, fmt::format("{} have {} rows, this transform was built for {} (got {})",
                                    what, got, expected, got));
}

double MeanOf(const Eigen::Ref<const Eigen::VectorXf>& x) {
  double s = 0.0;
  for (Index i = 0; i < x.size(); ++i) s += x(i);
  return x.size() > 0 ? s / static_cast<double>(x.size()) : 0.0;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options.

MnemoGOptions MnemoGOptions::Default() {
  MnemoGOptions o;
  o.memory.capacity = 512;  // M: ≤ 20% of a TD3 step at Hopper sizes (bench/mnemo_bench)
  o.memory.eviction = Eviction::kFifo;  // freshest gradients: staleness is B.2/B.3's bias B_t
  o.memory.seed = 0;
  o.retrieval = RetrievalOptions{};
  o.retrieval.similarity.kernel = SimilarityKernel::kEuclidean;  // eq. 59: a gradient FIELD
  o.retrieval.k = 16;  // top-k (App. F "optional top-k"); k = all costs ~4× at M = 10³ (bench)
  o.retrieval.k_min = 0;
  o.retrieval.k_max = 0;
  o.retrieval.weighting = Weighting::kSoftmax;   // eq. 58, τ = 1 (the reference's)
  o.fusion.form = FusionForm::kConvex;           // App. B / E: the form the theory analyses
  o.fusion.beta.reset();                         // the gate of eq. 10
  o.actor_update = ActorUpdateForm::kChainRule;  // App. E eq. 46: ∇^all through J_π
  o.perturbation = PerturbationSchedule{};       // unused by kChainRule; λ still logged
  o.query_states = MnemoStates::kMinibatch;      // ∇^hist(s_b) per minibatch state
  o.store_states = MnemoStates::kMinibatch;      // free: the seam hands over (s_b, ∇_b)
  o.store_per_update = 256;                      // the whole CleanRL minibatch
  o.clock = MnemoClock::kCaller;
  return o;
}

MnemoGOptions MnemoGOptions::LiteralAlg2() {
  MnemoGOptions o = Default();
  o.fusion.form = FusionForm::kRecursive;              // line 14: eq. 9
  o.fusion.beta.reset();                               // eq. 10
  o.actor_update = ActorUpdateForm::kPerturbedCritic;  // line 16: eq. 12
  o.retrieval = RetrievalOptions{};     // mixed κ (eq. 19), softmax over ALL items (eq. 58)
  o.store_per_update = 1;               // line 18: one (s_t, ∇_t) per actor update
  o.clock = MnemoClock::kActorUpdates;  // line 11: t = the actor-update index
  return o;
}

void MnemoGOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (memory.capacity > std::numeric_limits<std::uint32_t>::max())
    ThrowInvalid(f + ".memory.capacity", fmt::format("must be < 2^32 (got {})", memory.capacity));
  if (memory.eviction != Eviction::kFifo && memory.eviction != Eviction::kReservoir)
    ThrowInvalid(f + ".memory.eviction",
                 fmt::format("is not an Eviction (got {})", static_cast<int>(memory.eviction)));
  WithFieldPrefix(f + ".retrieval.similarity", [&] { retrieval.similarity.Validate(); });
  WithFieldPrefix(f + ".retrieval", [&] { retrieval.Validate(); });
  WithFieldPrefix(f + ".fusion", [&] { fusion.Validate(); });
  if (actor_update != ActorUpdateForm::kPerturbedCritic &&
      actor_update != ActorUpdateForm::kChainRule &&
      actor_update != ActorUpdateForm::kTargetRegression)
    ThrowInvalid(f + ".actor_update",
                 fmt::format("is not an ActorUpdateForm (got {})", static_cast<int>(actor_update)));
  WithFieldPrefix(f + ".perturbation", [&] { perturbation.Validate(); });
  for (const auto& [states, name] :
       {std::pair{query_states, ".query_states"}, std::pair{store_states, ".store_states"}})
    if (states != MnemoStates::kMinibatch && states != MnemoStates::kEnvironment)
      ThrowInvalid(f + name,
                   fmt::format("is not a MnemoStates (got {})", static_cast<int>(states)));
  if (store_per_update < 1)
    ThrowInvalid(f + ".store_per_update", fmt::format("must be >= 1 (got {})", store_per_update));
  if (clock != MnemoClock::kCaller && clock != MnemoClock::kActorUpdates)
    ThrowInvalid(f + ".clock",
                 fmt::format("is not a MnemoClock (got {})", static_cast<int>(clock)));
}

// ---------------------------------------------------------------------------------------------
// MnemoG.

MnemoG::MnemoG(int obs_dim, int action_dim, int batch_size, MnemoGOptions options)
    : options_((options.Validate(), std::move(options))),
      obs_dim_(RequireAtLeastOne(obs_dim, "mnemo.obs_dim")),
      action_dim_(RequireAtLeastOne(action_dim, "mnemo.action_dim")),
      memory_(obs_dim_, action_dim_, options_.memory) {
  RequireAtLeastOne(batch_size, "mnemo.batch_size");
  running_all_.setZero(action_dim_, 1);  // ∇^all_0 := 0 (eq. 9)
  env_query_.setZero(obs_dim_, 1);
  env_gradient_.setZero(action_dim_, 1);
  EnsureBatch(batch_size);
  // Grow the retrieval workspace to the full memory now (the first Apply then allocates only
  // what RetrieveBatch sizes by itself).
  retrieval_ws_.Reserve(static_cast<Index>(memory_.capacity()), obs_dim_, batch_size,
                        NeighbourCount(memory_.capacity(), options_.retrieval));
}

void MnemoG::EnsureBatch(Index b) {
  if (grad_in_.cols() == b) return;
  for (Eigen::MatrixXf* m : {&grad_in_, &hist_, &fused_, &perturbed_, &critic_grad_, &h_})
    m->setZero(action_dim_, b);
  q_.setZero(1, b);
  beta_.setZero(b);
}

void MnemoG::ObserveEnvironmentState(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  RequireSize(obs.size(), obs_dim_, "mnemo.environment_state");
  RequireFinite(obs, "mnemo.environment_state");
  env_query_.col(0) = obs.cast<float>();
  batched::RequireColumnsFloat32Safe(env_query_, "mnemo.environment_state");
  has_env_state_ = true;
}

void MnemoG::ObserveEnvironmentState(const Eigen::Ref<const Eigen::VectorXd>& obs,
                                     const Eigen::Ref<const Eigen::VectorXd>& action_gradient) {
  RequireSize(action_gradient.size(), action_dim_, "mnemo.environment_gradient");
  RequireFinite(action_gradient, "mnemo.environment_gradient");
  Eigen::MatrixXf g = action_gradient.cast<float>();
  batched::RequireColumnsFloat32Safe(g, "mnemo.environment_gradient");
  ObserveEnvironmentState(obs);
  env_gradient_ = g;
  has_env_gradient_ = true;
}

void MnemoG::SetProgress(double t) {
  if (!std::isfinite(t) || t < 0.0 || t > options_.perturbation.t_max)
    ThrowInvalid("mnemo.progress",
                 fmt::format("must be in [0, perturbation.t_max = {}] (got {})",
                             FormatNumber(options_.perturbation.t_max), FormatNumber(t)));
  progress_ = t;
}

double MnemoG::ProgressFor(std::int64_t actor_update_index) const {
  if (options_.clock == MnemoClock::kCaller) return progress_;
  const auto t = static_cast<double>(actor_update_index);  // Alg. 2 line 11
  if (actor_update_index < 0 || t > options_.perturbation.t_max)
    ThrowInvalid(
        "mnemo.perturbation.t_max",
        fmt::format("is below the actor-update index {} of the clock actor_updates; set it to "
                    "the run's number of actor updates (got {})",
                    actor_update_index, FormatNumber(options_.perturbation.t_max)));
  return t;
}

void MnemoG::Apply(const Eigen::Ref<const Eigen::MatrixXf>& states,
                   const Eigen::Ref<const Eigen::MatrixXf>& actions,
                   Eigen::Ref<Eigen::MatrixXf> grads,
                   CriticProbe& critic,
                   std::int64_t actor_update_index) {
  const Index b = states.cols();
  RequireColumns(states.rows(), obs_dim_, "states", "mnemo.obs_dim");
  RequireColumns(actions.rows(), action_dim_, "actions", "mnemo.action_dim");
  RequireColumns(grads.rows(), action_dim_, "grads", "mnemo.action_dim");
  MNEMO_CHECK(b >= 1 && actions.cols() == b && grads.cols() == b)
      << b << " " << actions.cols() << " " << grads.cols();
  if (options_.query_states == MnemoStates::kEnvironment && !has_env_state_)
    ThrowInvalid(
        "mnemo.query_states",
        "environment needs ObserveEnvironmentState(obs) before the actor update (got none)");
  if (options_.store_states == MnemoStates::kEnvironment && !has_env_gradient_)
    ThrowInvalid(
        "mnemo.store_states",
        "environment needs ObserveEnvironmentState(obs, action_gradient) before each actor "
        "update (got none since the last store)");
  const double t = ProgressFor(actor_update_index);
  EnsureBatch(b);
  grad_in_ = grads;  // ∇_b (eq. 8), kept: H stores the raw gradients (line 18)

  // 1. ∇^hist (line 13; eq. 14, 19–21, 58), before the store.
  const bool env_query = options_.query_states == MnemoStates::kEnvironment;
  batched::RetrieveBatch(memory_,
                         env_query ? Eigen::Ref<const Eigen::MatrixXf>(env_query_) : states,
                         options_.retrieval, retrieval_ws_, retrieval_);
  if (env_query)
    hist_.colwise() = retrieval_.grad_hist.col(0);  // ∇^hist(s_t) for every column
  else
    hist_ = retrieval_.grad_hist;  // ∇^hist(s_b)

  // 2. β_b (eq. 10 or fixed) and ∇^all_b (eq. 9 with the shared ∇^all_{t−1}, or App. B / E).
  batched::FuseGradientBatch(grad_in_, hist_, running_all_, options_.fusion, fused_, beta_);

  // 3. λ_t and a_pert,b = a_b + λ_t ∇^all_b / (‖∇^all_b‖ + ε) (eq. 11).
  double lambda = options_.perturbation.Lambda(t);
  if (options_.actor_update != ActorUpdateForm::kChainRule)
    lambda = batched::PerturbActionBatch(actions, fused_, t, options_.perturbation, perturbed_);

  // 4. h_b (line 16): ∂Q/∂a at a_pert (eq. 12), ∇^all (eq. 46) or a_pert − a (regression).
  if (options_.actor_update == ActorUpdateForm::kPerturbedCritic)
    critic.Evaluate(perturbed_, q_, critic_grad_);
  batched::ActorActionDirectionBatch(options_.actor_update, actions, fused_, perturbed_,
                                     critic_grad_, h_);
  grads = h_;

  // Statistics of this update (Lemma B.1's variances over the minibatch).
  stats_.actor_update_index = actor_update_index;
  stats_.mean_beta = MeanOf(beta_);
  stats_.lambda = lambda;
  stats_.progress = t;
  stats_.memory_was_empty = retrieval_.empty;
  stats_.mean_retrieval_distance = MeanOf(retrieval_.mean_distance);
  stats_.mean_nearest_distance = MeanOf(retrieval_.nearest_distance);
  stats_.mean_neighbours = retrieval_.count.cast<double>().mean();
  stats_.fused_variance = batched::AcrossBatchVariance(fused_);
  stats_.instantaneous_variance = batched::AcrossBatchVariance(grad_in_);
  stats_.direction_variance = batched::AcrossBatchVariance(h_);

  // ∇^all_{t−1} for the next update: the minibatch mean of this update's ∇^all_b.
  running_all_ = fused_.rowwise().mean();

  // 5. Store (line 18).
  if (options_.store_states == MnemoStates::kMinibatch) {
    const Index n = std::min<Index>(options_.store_per_update, b);
    memory_.Insert(states.leftCols(n), grad_in_.leftCols(n));
    stats_.stored = static_cast<std::size_t>(n);
  } else {
    memory_.Insert(env_query_, env_gradient_);  // (s_t, ∇_a Q(s_t, μ(s_t)))
    has_env_gradient_ = false;
    stats_.stored = 1;
  }
  stats_.memory_size = memory_.size();
}

// ---------------------------------------------------------------------------------------------
// Checkpoints.

void MnemoG::Save(std::ostream& out) const {
  WriteRecordTag(out, kMnemoGMagic, kMnemoGVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(obs_dim_));
  w.U32(static_cast<std::uint32_t>(action_dim_));
  w.U64(memory_.capacity());
  w.U32(static_cast<std::uint32_t>(memory_.options().eviction));
  w.U64(memory_.options().seed);
  // The memory: slots 0..n−1 (state, then gradient), the FIFO head, the push count, the Rng.
  const std::size_t n = memory_.size();
  const bool ring =
      memory_.options().eviction == Eviction::kFifo && n == memory_.capacity() && n > 0;
  w.U64(n);
  w.U64(ring ? memory_.Slot(0) : 0);
  w.U64(memory_.pushes());
  Eigen::VectorXf row_s(obs_dim_), row_g(action_dim_);
  for (std::size_t slot = 0; slot < n; ++slot) {
    row_s = memory_.keys().row(static_cast<Index>(slot)).transpose();
    row_g = memory_.values().row(static_cast<Index>(slot)).transpose();
    w.F32s(row_s.data(), row_s.size());
    w.F32s(row_g.data(), row_g.size());
  }
  nn::BinaryWriter(out).String(memory_.rng().Save());
  // ∇^all_{t−1}, the clock, the pending environment state / pair.
  w.F32s(running_all_.data(), running_all_.size());
  w.F64(progress_);
  w.U32(has_env_state_ ? 1 : 0);
  w.U32(has_env_gradient_ ? 1 : 0);
  w.F32s(env_query_.data(), env_query_.size());
  w.F32s(env_gradient_.data(), env_gradient_.size());
  // The last stats (a resumed run logs the same).
  w.I64(stats_.actor_update_index);
  for (double x : {stats_.mean_beta, stats_.lambda, stats_.progress, stats_.mean_retrieval_distance,
                   stats_.mean_nearest_distance, stats_.mean_neighbours, stats_.fused_variance,
                   stats_.instantaneous_variance, stats_.direction_variance})
    w.F64(x);
  w.U32(stats_.memory_was_empty ? 1 : 0);
  w.U64(stats_.memory_size);
  w.U64(stats_.stored);
}

void MnemoG::Load(std::istream& in) {
  ReadRecordTag(in, kMnemoGMagic, kMnemoGVersion, "mnemo");
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim_), "mnemo.obs_dim", "transform");
  r.ExpectU32(static_cast<std::uint32_t>(action_dim_), "mnemo.action_dim", "transform");
  r.ExpectU64(memory_.capacity(), "mnemo.memory.capacity", "transform");
  r.ExpectU32(static_cast<std::uint32_t>(memory_.options().eviction), "mnemo.memory.eviction",
              "transform");
  r.ExpectU64(memory_.options().seed, "mnemo.memory.seed", "transform");
  const std::uint64_t n = r.U64("mnemo.memory.size");
  if (n > memory_.capacity())
    ThrowInvalid("mnemo.memory.size",
                 fmt::format("must be <= capacity {} (got {})", memory_.capacity(), n));
  const std::uint64_t head = r.U64("mnemo.memory.head");
  const std::uint64_t pushes = r.U64("mnemo.memory.pushes");
  Eigen::MatrixXf keys(obs_dim_, static_cast<Index>(n)), values(action_dim_, static_cast<Index>(n));
  for (Index slot = 0; slot < keys.cols(); ++slot) {
    r.F32s(keys.col(slot).data(), static_cast<std::size_t>(obs_dim_), "mnemo.memory.states");
    r.F32s(values.col(slot).data(), static_cast<std::size_t>(action_dim_),
           "mnemo.memory.gradients");
  }
  const std::string rng_state = nn::BinaryReader(in).String("mnemo.memory.rng");
  Eigen::MatrixXf running(action_dim_, 1), env_query(obs_dim_, 1), env_gradient(action_dim_, 1);
  r.F32s(running.data(), static_cast<std::size_t>(action_dim_), "mnemo.running_fused");
  const double progress = r.F64("mnemo.progress");
  const std::uint32_t has_state = r.U32("mnemo.has_environment_state");
  const std::uint32_t has_gradient = r.U32("mnemo.has_environment_gradient");
  r.F32s(env_query.data(), static_cast<std::size_t>(obs_dim_), "mnemo.environment_state");
  r.F32s(env_gradient.data(), static_cast<std::size_t>(action_dim_), "mnemo.environment_gradient");
  MnemoGStats stats;
  stats.actor_update_index = r.I64("mnemo.stats.actor_update_index");
  for (double* x :
       {&stats.mean_beta, &stats.lambda, &stats.progress, &stats.mean_retrieval_distance,
        &stats.mean_nearest_distance, &stats.mean_neighbours, &stats.fused_variance,
        &stats.instantaneous_variance, &stats.direction_variance})
    *x = r.F64("mnemo.stats");
  stats.memory_was_empty = r.U32("mnemo.stats.memory_was_empty") != 0;
  stats.memory_size = r.U64("mnemo.stats.memory_size");
  stats.stored = r.U64("mnemo.stats.stored");
  batched::RequireFiniteFloat(running, "mnemo.running_fused");
  if (!std::isfinite(progress) || progress < 0.0)
    ThrowInvalid("mnemo.progress", fmt::format("must be finite and >= 0 (got {})", progress));
  // Everything read and checked: restore into a copy of the memory, then commit.
  batched::GradientMemory memory = memory_;
  memory.RestoreState(keys, values, static_cast<std::size_t>(head), pushes);
  memory.rng().Restore(rng_state, "mnemo.memory.rng");
  memory_ = std::move(memory);
  running_all_ = running;
  progress_ = progress;
  has_env_state_ = has_state != 0;
  has_env_gradient_ = has_gradient != 0;
  env_query_ = env_query;
  env_gradient_ = env_gradient;
  stats_ = stats;
}

// ---------------------------------------------------------------------------------------------
// Names.

const char* ToString(MnemoStates states) {
  switch (states) {
    case MnemoStates::kMinibatch:
      return "minibatch";
    case MnemoStates::kEnvironment:
      return "environment";
  }
  return "?";
}

MnemoStates ParseMnemoStates(std::string_view name, std::string_view field) {
  if (name == "minibatch") return MnemoStates::kMinibatch;
  if (name == "environment") return MnemoStates::kEnvironment;
  ThrowInvalid(field, fmt::format("must be minibatch or environment (got \"{}\")", name));
}

const char* ToString(MnemoClock clock) {
  switch (clock) {
    case MnemoClock::kCaller:
      return "caller";
    case MnemoClock::kActorUpdates:
      return "actor_updates";
  }
  return "?";
}

MnemoClock ParseMnemoClock(std::string_view name, std::string_view field) {
  if (name == "caller") return MnemoClock::kCaller;
  if (name == "actor_updates") return MnemoClock::kActorUpdates;
  ThrowInvalid(field, fmt::format("must be caller or actor_updates (got \"{}\")", name));
}

}  // namespace mnemo::agents
