#include "agents/td3/td3.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <istream>
#include <ostream>
#include <string>
#include <thread>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/init.h"
#include "agents/nn/param_ops.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kTd3Magic[] = "MNEMO-T3";
constexpr std::uint32_t kTd3Version = 1;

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

// The persistent worker of threads = 2: runs one posted job at a time on its own thread. The job
// and the calling thread order their shared steps through two monotone stage counters (each
// written by one side only): WaitFor(stage, v) returns once the other side has Signal()led v or
// more. Blocking waits are C++20 atomic waits (a futex on Linux): no allocation, no busy loop
// beyond the library's short spin.
class TD3::Worker {
 public:
  // A bit set (Abort) by a side that stopped on an exception: it releases every wait of the other
  // side for a stage not reached, whose WaitFor then returns false (and which then stops too,
  // doing no more than one thread would have done before the same exception). Stages reached
  // before the abort still count.
  static constexpr int kAbort = 1 << 20;
  // The caller's steps the worker waits for, and the worker's steps the caller waits for.
  enum MainStage : int {
    kNoiseReady = 1,         // ε drawn
    kTargetActionsHalf = 2,  // a' in the caller's columns
    kTargetsReady = 3,       // y
    kCriticOneStepped = 4,   // φ1 stepped (the actor step reads Q1 at its new parameters)
    kActionGradReady = 5,    // dL/da (after the transform)
    kActorDeltasHalf = 6,    // the actor's δ_l in the caller's columns
    kActorGradHalf = 7,      // dL/dθ in the caller's rows
  };
  enum WorkerStage : int {
    kTargetActionsHalfDone = 1,  // a' in the worker's columns
    kTargetCriticTwoDone = 2,    // Q2'(s', a')
    kActionGradHalfDone = 3,     // ∂Q1/∂a in the worker's columns
    kActorDeltasHalfDone = 4,    // the actor's δ_l in the worker's columns
    kActorGradHalfDone = 5,      // dL/dθ in the worker's rows
    kActorAdamHalfDone = 6,      // the worker's entries of θ stepped
  };

  std::atomic<int> main_stage{0};
  std::atomic<int> worker_stage{0};

  Worker() : thread_([this] { Loop(); }) {}
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;
  ~Worker() {
    stop_.store(true, std::memory_order_relaxed);
    posted_.fetch_add(1, std::memory_order_release);
    posted_.notify_one();
    thread_.join();
  }

  // Starts job(context) on the worker; the previous job must have been waited for.
  void Post(void (*job)(void*), void* context) {
    job_ = job;
    context_ = context;
    error_ = nullptr;
    main_stage.store(0, std::memory_order_relaxed);
    worker_stage.store(0, std::memory_order_relaxed);
    posted_.fetch_add(1, std::memory_order_release);
    posted_.notify_one();
  }
  // Waits until the posted job has returned.
  void WaitDone() {
    const unsigned target = posted_.load(std::memory_order_relaxed);
    for (unsigned d; (d = done_.load(std::memory_order_acquire)) != target;)
      done_.wait(d, std::memory_order_acquire);
  }
  // WaitDone, then rethrows what the job threw, if anything.
  void Wait() {
    WaitDone();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

  // Waits until `stage` has reached `value` (true) or the other side aborted before (false).
  // Spins a little first: the other side is usually microseconds away, and waking a sleeping
  // thread costs tens of microseconds on a virtual machine (~0.1 ms per update here).
  [[nodiscard]] static bool WaitFor(std::atomic<int>& stage, int value) {
    SpinWhile([&] { return Pending(stage.load(std::memory_order_acquire), value); });
    for (;;) {
      const int v = stage.load(std::memory_order_acquire);
      if ((v & ~kAbort) >= value) return true;
      if ((v & kAbort) != 0) return false;
      stage.wait(v, std::memory_order_acquire);
    }
  }
  static void Abort(std::atomic<int>& stage) {
    stage.fetch_or(kAbort, std::memory_order_release);
    stage.notify_all();
  }
  static void Signal(std::atomic<int>& stage, int value) {
    stage.store(value, std::memory_order_release);
    stage.notify_all();
  }

 private:
  static constexpr int kSpins = 2000;  // pause instructions: some tens of microseconds
  static bool Pending(int v, int value) { return (v & ~kAbort) < value && (v & kAbort) == 0; }
  template <class Pending>
  static void SpinWhile(Pending pending) {
    for (int i = 0; i < kSpins && pending(); ++i) {
#if defined(__x86_64__)
      __builtin_ia32_pause();
#endif
    }
  }

  void Loop() {
    unsigned seen = 0;
    for (;;) {
      SpinWhile([&] { return posted_.load(std::memory_order_acquire) == seen; });
      for (unsigned p; (p = posted_.load(std::memory_order_acquire)) == seen;)
        posted_.wait(p, std::memory_order_acquire);
      ++seen;
      if (stop_.load(std::memory_order_relaxed)) return;
      try {
        job_(context_);
      } catch (...) {
        error_ = std::current_exception();
        Abort(worker_stage);
      }
      done_.store(seen, std::memory_order_release);
      done_.notify_one();
    }
  }

  std::atomic<unsigned> posted_{0};
  std::atomic<unsigned> done_{0};
  std::atomic<bool> stop_{false};
  void (*job_)(void*) = nullptr;
  void* context_ = nullptr;
  std::exception_ptr error_;
  std::thread thread_;  // last: starts once the members above exist
};

void TD3::WorkerDeleter::operator()(Worker* w) const {
  delete w;
}

TD3::WorkerHandle::WorkerHandle(int threads) : worker_(threads >= 2 ? new Worker : nullptr) {}

TD3::WorkerHandle::WorkerHandle(const WorkerHandle& other)
    : worker_(other.worker_ ? new Worker : nullptr) {}

TD3::WorkerHandle& TD3::WorkerHandle::operator=(const WorkerHandle& other) {
  if (!other.worker_)
    worker_.reset();
  else if (!worker_)
    worker_.reset(new Worker);
  return *this;
}

TD3Options TD3Options::CleanRLDefaults() {
  return TD3Options{};  // every default above is CleanRL's
}

TD3Options TD3Options::PaperDefaults() {
  TD3Options o;
  o.actor_hidden = {400, 300};                // XuanCe actor_hidden_size
  o.critic_hidden = {400, 300};               // XuanCe critic_hidden_size
  o.activation = nn::Activation::kLeakyRelu;  // XuanCe leaky_relu (slope 0.01)
  o.actor_optimizer.learning_rate = 1e-3;     // XuanCe actor_learning_rate
  o.critic_optimizer.learning_rate = 1e-3;    // XuanCe critic_learning_rate
  o.gamma = 0.99;                             // XuanCe gamma
  o.tau = 0.005;                              // XuanCe tau
  o.policy_noise = 0.2;                       // not in XuanCe's config: TD3 paper's 0.2
  o.noise_clip = 0.5;                         // not in XuanCe's config: TD3 paper's 0.5
  o.policy_frequency = 2;                     // XuanCe actor_update_delay
  o.exploration_noise = 0.1;                  // XuanCe start/end_noise 0.1
  o.batch_size = 256;                         // XuanCe batch_size
  o.buffer_size = 200'000;                    // XuanCe buffer_size
  o.learning_starts = 25'000;                 // XuanCe start_training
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
  nn::RequireHiddenSizes(actor_hidden, f + ".actor_hidden");
  nn::RequireHiddenSizes(critic_hidden, f + ".critic_hidden");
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
  if (threads < 1 || threads > 2)
    ThrowInvalid(f + ".threads", "must be 1 or 2 (got " + std::to_string(threads) + ")");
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
      qf2_adam_(qf2_, options_.critic_optimizer),
      worker_(options_.threads) {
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
    if (worker_.get() != nullptr) {  // the worker's workspace, through the shared networks
      for (nn::Mlp* net : {&actor_, &actor_target_, &qf1_}) {
        const Eigen::MatrixXf& in = net == &qf1_ ? sa : s;
        net->PrepareBatch(b);
        net->ForwardColumns(in, 0, b, worker_gemm_);
        net->BackwardColumns(Eigen::MatrixXf::Zero(net->output_dim(), b), 0, b, true, worker_gemm_);
        net->ParamGradPart(0, 1, nn::ParamGrad::kOverwrite, worker_gemm_);
        net->ZeroGrad();
      }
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
  dq_[0].resize(1, b);
  dq_[1].resize(1, b);
  actor_in_.resize(obs_dim_ + act, b);
  mu_.resize(act, b);
  action_grad_.resize(act, b);
  ones_.setOnes(1, b);
}

void TD3::TargetNoise(Eigen::Index b, Rng& rng) {
  // Target-policy smoothing: ε = clip(policy_noise · z, ±noise_clip) ⊙ scale (TD3 paper §5.3).
  const int act = action_dim();
  const auto sigma = static_cast<float>(options_.policy_noise);
  const auto clip = static_cast<float>(options_.noise_clip);
  for (Eigen::Index i = 0; i < b; ++i)
    for (int j = 0; j < act; ++j)
      noise_(j, i) =
          std::clamp(sigma * static_cast<float>(rng.Normal()), -clip, clip) * bounds_.scale[j];
}

void TD3::TargetActorColumns(const ReplayBatch& batch,
                             Eigen::Index begin,
                             Eigen::Index end,
                             nn::GemmWorkspace& ws) {
  // μ_θ'(s') in columns [begin, end), and s' into the target critics' input [s'; a'].
  const Eigen::Index n = end - begin;
  next_in_.topRows(obs_dim_).middleCols(begin, n) = batch.next_obs.middleCols(begin, n);
  actor_target_.ForwardColumns(batch.next_obs, begin, end, ws);
}

void TD3::SmoothTargetActionColumns(Eigen::Index begin, Eigen::Index end) {
  // a' = clip(μ_θ'(s') + ε, low, high), written straight into [s'; a'].
  const int act = action_dim();
  const Eigen::Index n = end - begin;
  next_in_.bottomRows(act).middleCols(begin, n) =
      actor_target_.output().middleCols(begin, n) + noise_.middleCols(begin, n);
  for (Eigen::Index i = begin; i < end; ++i)
    for (int j = 0; j < act; ++j)
      next_in_(obs_dim_ + j, i) =
          std::clamp(next_in_(obs_dim_ + j, i), bounds_.low[j], bounds_.high[j]);
}

void TD3::ActionGradientColumns(const ReplayBatch& batch,
                                Eigen::Index begin,
                                Eigen::Index end,
                                nn::GemmWorkspace& ws) {
  // g = ∂Q1/∂a at (s, μ(s)) in columns [begin, end): DeterministicPolicyGradientAfterForward's
  // first half (deterministic_actor_critic.cc), on the actor's last Forward.
  const int act = action_dim();
  const Eigen::Index n = end - begin;
  mu_.middleCols(begin, n) = actor_.output().middleCols(begin, n);
  actor_in_.topRows(obs_dim_).middleCols(begin, n) = batch.obs.middleCols(begin, n);
  actor_in_.bottomRows(act).middleCols(begin, n) = mu_.middleCols(begin, n);
  qf1_.ForwardColumns(actor_in_, begin, end, ws);
  qf1_.BackwardColumns(ones_, begin, end, /*want_input_grad=*/true, ws);
  action_grad_.middleCols(begin, n) = qf1_.input_grad().bottomRows(act).middleCols(begin, n);
}

void TD3::Targets(const ReplayBatch& batch) {
  // Clipped double-Q target y = r + γ (1 − d) min(Q1'(s', a'), Q2'(s', a')); target_q_ holds Q1'
  // on entry, qf2_target_'s last Forward is Q2'.
  const auto gamma = static_cast<float>(options_.gamma);
  const auto q2_next = qf2_target_.output();
  for (Eigen::Index i = 0; i < batch.size(); ++i) {
    const float min_q = std::min(target_q_(0, i), q2_next(0, i));
    target_q_(0, i) = batch.reward(0, i) + ((1.0f - batch.terminated(0, i)) * gamma) * min_q;
  }
}

void TD3::CriticStep(int k, double& sum_q, double& sum_sq) {
  // L_k = mean (Q_k(s, a) − y)², dL/dQ_k = 2 (Q_k − y)/B, on critic k's last Forward (on [s; a]).
  nn::Mlp& critic = k == 0 ? qf1_ : qf2_;
  Eigen::MatrixXf& dq = dq_[k];
  const auto q = critic.output();
  const float two_over_b = 2.0f / static_cast<float>(q.cols());
  for (Eigen::Index i = 0; i < q.cols(); ++i) {
    const float residual = q(0, i) - target_q_(0, i);
    dq(0, i) = two_over_b * residual;
    sum_q += q(0, i);
    sum_sq += static_cast<double>(residual) * residual;
  }
  critic.Backward(dq, nn::ParamGrad::kOverwrite);
  (k == 0 ? qf1_adam_ : qf2_adam_).Step(critic);
}

TD3UpdateStats TD3::Update(const ReplayBatch& batch, Rng& rng, ActionGradientTransform* transform) {
  RequireBatchShape(batch, obs_dim_, action_dim());
  const Eigen::Index b = batch.size();
  EnsureBatch(b);
  TD3UpdateStats stats;
  stats.update = ++num_updates_;
  critic_in_.topRows(obs_dim_) = batch.obs;
  critic_in_.bottomRows(action_dim()) = batch.action;
  double sum_q[2] = {0.0, 0.0}, sum_sq[2] = {0.0, 0.0};
  if (worker_.get() != nullptr) {
    UpdateTwoThreads(batch, rng, transform, stats, sum_q, sum_sq);
  } else {
    TargetNoise(b, rng);            // ε
    actor_target_.PrepareBatch(b);  // a'
    TargetActorColumns(batch, 0, b, actor_target_.workspace());
    SmoothTargetActionColumns(0, b);
    target_q_ = qf1_target_.Forward(next_in_);     // Q1'(s', a'), overwritten by y
    qf2_target_.Forward(next_in_);                 // Q2'(s', a')
    Targets(batch);                                // y
    for (int k = 0; k < 2; ++k) {                  // one Adam step on each critic
      (k == 0 ? qf1_ : qf2_).Forward(critic_in_);  // Q_k(s, a)
      CriticStep(k, sum_q[k], sum_sq[k]);
    }
    // Delayed actor and target updates, every policy_frequency-th update.
    if (num_updates_ % options_.policy_frequency == 0) {
      stats.actor_updated = true;
      stats.actor_loss = UpdateActor(batch.obs, transform);
      nn::PolyakUpdate(actor_, actor_target_, options_.tau);  // θ' ← τ θ + (1 − τ) θ'
      nn::PolyakUpdate(qf1_, qf1_target_, options_.tau);      // φ1' ← τ φ1 + (1 − τ) φ1'
      nn::PolyakUpdate(qf2_, qf2_target_, options_.tau);      // φ2' ← τ φ2 + (1 − τ) φ2'
    }
  }
  const double inv_b = 1.0 / static_cast<double>(b);
  stats.qf1_loss = sum_sq[0] * inv_b;
  stats.qf2_loss = sum_sq[1] * inv_b;
  stats.qf1_mean = sum_q[0] * inv_b;
  stats.qf2_mean = sum_q[1] * inv_b;
  stats.target_mean = target_q_.cast<double>().mean();
  return stats;
}

// The worker's share (see the top of td3.h); the caller's is UpdateTwoThreads, which says what
// each stage means. If the caller aborts (an exception in its part, e.g. from the transform), the
// worker stops at its next wait: the actor and the target updates wait for dL/da, so that an
// exception leaves the same state as with one thread (both critics stepped, θ and no target moved).
void TD3::WorkerPart() {
  Worker& w = *worker_.get();
  const ReplayBatch& batch = *worker_batch_;
  const Eigen::Index b = batch.size(), c = split_;
  TargetActorColumns(batch, c, b, worker_gemm_);  // μ_θ'(s'), while the caller draws ε
  if (!Worker::WaitFor(w.main_stage, Worker::kNoiseReady)) return;
  SmoothTargetActionColumns(c, b);  // a'
  Worker::Signal(w.worker_stage, Worker::kTargetActionsHalfDone);
  if (!Worker::WaitFor(w.main_stage, Worker::kTargetActionsHalf)) return;
  qf2_target_.Forward(next_in_);  // Q2'(s', a')
  Worker::Signal(w.worker_stage, Worker::kTargetCriticTwoDone);
  qf2_.Forward(critic_in_);                                                        // Q2(s, a)
  if (worker_actor_update_) actor_.ForwardColumns(batch.obs, c, b, worker_gemm_);  // μ_θ(s)
  if (!Worker::WaitFor(w.main_stage, Worker::kTargetsReady)) return;
  CriticStep(1, worker_sum_q_, worker_sum_sq_);
  if (!worker_actor_update_) return;
  if (!Worker::WaitFor(w.main_stage, Worker::kCriticOneStepped)) return;
  ActionGradientColumns(batch, c, b, worker_gemm_);
  Worker::Signal(w.worker_stage, Worker::kActionGradHalfDone);
  if (!Worker::WaitFor(w.main_stage, Worker::kActionGradReady)) return;
  actor_.BackwardColumns(action_grad_, c, b, /*want_input_grad=*/false, worker_gemm_);
  Worker::Signal(w.worker_stage, Worker::kActorDeltasHalfDone);
  if (!Worker::WaitFor(w.main_stage, Worker::kActorDeltasHalf)) return;
  actor_.ParamGradPart(1, 2, nn::ParamGrad::kOverwrite, worker_gemm_);
  Worker::Signal(w.worker_stage, Worker::kActorGradHalfDone);
  if (!Worker::WaitFor(w.main_stage, Worker::kActorGradHalf)) return;
  actor_adam_.Apply(actor_step_, actor_.params(), actor_.grads(), param_split_,
                    actor_.num_params());
  Worker::Signal(w.worker_stage, Worker::kActorAdamHalfDone);
  nn::PolyakUpdate(qf2_, qf2_target_, options_.tau);  // φ2' ← τ φ2 + (1 − τ) φ2'
}

void TD3::UpdateTwoThreads(const ReplayBatch& batch,
                           Rng& rng,
                           ActionGradientTransform* transform,
                           TD3UpdateStats& stats,
                           double sum_q[2],
                           double sum_sq[2]) {
  Worker& w = *worker_.get();
  const Eigen::Index b = batch.size();
  const bool actor_update = num_updates_ % options_.policy_frequency == 0;
  // The split: the caller takes columns [0, c) of the shared networks' passes and the first
  // entries of θ, the worker the rest (on multiples of 16, so that the element-wise loops' vector
  // and scalar parts fall where they fall for the whole batch; a small batch is not split).
  split_ = b >= 32 ? b / 2 / 16 * 16 : b;
  param_split_ = actor_.num_params() / 2 / 16 * 16;
  actor_target_.PrepareBatch(b);
  if (actor_update) actor_.PrepareBatch(b);
  worker_batch_ = &batch;
  worker_actor_update_ = actor_update;
  worker_sum_q_ = worker_sum_sq_ = 0.0;
  w.Post([](void* self) { static_cast<TD3*>(self)->WorkerPart(); }, this);
  // Whatever happens here (a throwing transform), the worker is stopped and joined before Update
  // returns or unwinds, so it never outlives the step it works on.
  struct Join {
    Worker& w;
    bool finished = false;
    ~Join() {
      if (finished) return;
      Worker::Abort(w.main_stage);
      w.WaitDone();
    }
  } join{w};
  // A wait for the worker; if the worker aborted on an exception, rethrows it.
  auto need = [&w](int stage) {
    if (!Worker::WaitFor(w.worker_stage, stage)) w.Wait();
  };
  const Eigen::Index c = split_;
  nn::GemmWorkspace& ws = actor_.workspace();  // the caller's workspace for the shared passes

  TargetNoise(b, rng);  // ε, on this thread (the Rng is the caller's)
  Worker::Signal(w.main_stage, Worker::kNoiseReady);
  TargetActorColumns(batch, 0, c, ws);  // a' in [0, c)
  SmoothTargetActionColumns(0, c);
  Worker::Signal(w.main_stage, Worker::kTargetActionsHalf);
  need(Worker::kTargetActionsHalfDone);
  target_q_ = qf1_target_.Forward(next_in_);                     // Q1'(s', a')
  qf1_.Forward(critic_in_);                                      // Q1(s, a)
  if (actor_update) actor_.ForwardColumns(batch.obs, 0, c, ws);  // μ_θ(s): θ is not stepped yet
  need(Worker::kTargetCriticTwoDone);
  Targets(batch);
  Worker::Signal(w.main_stage, Worker::kTargetsReady);
  CriticStep(0, sum_q[0], sum_sq[0]);
  if (actor_update) {
    qf1_.PrepareBatch(b);
    Worker::Signal(w.main_stage, Worker::kCriticOneStepped);
    ActionGradientColumns(batch, 0, c, ws);
    need(Worker::kActionGradHalfDone);
    // The rest of DeterministicPolicyGradientAfterForward: the loss, the transform, dL/da.
    stats.actor_updated = true;
    stats.actor_loss = -qf1_.output().cast<double>().mean();  // L = −mean Q1(s, μ(s))
    if (transform != nullptr) {
      CriticProbe probe(qf1_, actor_in_, ones_, obs_dim_);
      transform->Apply(batch.obs, mu_, action_grad_, probe, num_actor_updates_);
    }
    action_grad_ *= -1.0f / static_cast<float>(b);  // dL/da_i = −g_i / B
    actor_step_ = actor_adam_.Advance();
    Worker::Signal(w.main_stage, Worker::kActionGradReady);
    actor_.BackwardColumns(action_grad_, 0, c, /*want_input_grad=*/false, ws);
    Worker::Signal(w.main_stage, Worker::kActorDeltasHalf);
    need(Worker::kActorDeltasHalfDone);
    actor_.ParamGradPart(0, 2, nn::ParamGrad::kOverwrite, ws);
    Worker::Signal(w.main_stage, Worker::kActorGradHalf);
    need(Worker::kActorGradHalfDone);
    actor_adam_.Apply(actor_step_, actor_.params(), actor_.grads(), 0, param_split_);
    ++num_actor_updates_;
    nn::PolyakUpdate(qf1_, qf1_target_, options_.tau);  // φ1' ← τ φ1 + (1 − τ) φ1'
    need(Worker::kActorAdamHalfDone);
    nn::PolyakUpdate(actor_, actor_target_, options_.tau);  // θ' ← τ θ + (1 − τ) θ'
  }
  join.finished = true;
  w.Wait();  // rethrows the worker's exception, if any
  sum_q[1] = worker_sum_q_;
  sum_sq[1] = worker_sum_sq_;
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
  WriteRecordTag(out, kTd3Magic, kTd3Version);
  nn::BinaryWriter w(out);
  w.I64(num_updates_);
  w.I64(num_actor_updates_);
  for (const nn::Mlp* net : {&actor_, &actor_target_, &qf1_, &qf2_, &qf1_target_, &qf2_target_})
    net->Save(out);
  for (const nn::Adam* adam : {&actor_adam_, &qf1_adam_, &qf2_adam_}) adam->Save(out);
}

void TD3::Load(std::istream& in) {
  ReadRecordTag(in, kTd3Magic, kTd3Version, "td3");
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
