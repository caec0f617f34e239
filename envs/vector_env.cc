#include "envs/vector_env.h"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <utility>

#include "core/errors.h"
#include "envs/registry.h"

namespace mnemo::envs {
namespace {

bool SameSpace(const Space& a, const Space& b) {
  return a.kind() == b.kind() && a.dtype() == b.dtype() && a.n() == b.n() && a.dim() == b.dim() &&
         a.low() == b.low() && a.high() == b.high();
}

std::string CopyField(int index) {
  return "VectorEnv copy " + std::to_string(index);
}

// Spins (with the pause hint) while `pending()` holds, at most some tens of microseconds: the next
// step, or the other thread's last copy, is usually that close, and waking a sleeping thread costs
// tens of microseconds on a virtual machine. Then the caller sleeps on its condition variable.
template <class Pending>
void SpinWhile(Pending pending) {
  for (int i = 0; i < 2000 && pending(); ++i) {
#if defined(__x86_64__)
    __builtin_ia32_pause();
#endif
  }
}

}  // namespace

VectorEnv::VectorEnv(int num_envs, const Factory& factory, const VectorEnvOptions& options) {
  if (num_envs <= 0)
    ThrowInvalid("VectorEnv.num_envs", "must be positive (got " + std::to_string(num_envs) + ")");
  if (options.num_threads < 0)
    ThrowInvalid("VectorEnv.num_threads",
                 "must be >= 0 (got " + std::to_string(options.num_threads) + ")");
  envs_.reserve(num_envs);
  for (int i = 0; i < num_envs; ++i) {
    std::unique_ptr<Env> env = factory(i);
    if (env == nullptr) ThrowInvalid(CopyField(i), "the factory returned no env");
    if (i > 0 && (!SameSpace(env->observation_space(), envs_[0]->observation_space()) ||
                  !SameSpace(env->action_space(), envs_[0]->action_space())))
      ThrowInvalid(CopyField(i), "spaces " + env->observation_space().ToString() + " / " +
                                     env->action_space().ToString() + " differ from copy 0's " +
                                     envs_[0]->observation_space().ToString() + " / " +
                                     envs_[0]->action_space().ToString());
    envs_.push_back(std::move(env));
  }
  claimed_ = std::make_unique<std::atomic<bool>[]>(static_cast<std::size_t>(num_envs));
  const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  num_threads_ = std::min(num_envs, options.num_threads == 0 ? hardware : options.num_threads);
  workers_.reserve(num_threads_ - 1);
  try {
    for (int t = 1; t < num_threads_; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
  } catch (...) {  // std::thread failed to start: stop the ones that did, then report
    StopWorkers();
    throw;
  }
}

void VectorEnv::StopWorkers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_.store(true, std::memory_order_release);
  }
  work_ready_.notify_all();
  for (std::thread& worker : workers_) worker.join();
  workers_.clear();
}

VectorEnv::~VectorEnv() {
  StopWorkers();
}

Env& VectorEnv::env(int index) {
  if (index < 0 || index >= num_envs())
    ThrowInvalid("VectorEnv.env", "index " + std::to_string(index) + " not in [0, " +
                                      std::to_string(num_envs()) + ")");
  return *envs_[index];
}

// Runs the task on the copies of this thread's share, thread, thread + T, thread + 2T, … (T =
// num_threads_), in that order, then on the copies of the other shares that nobody has taken yet,
// from the back of each share. A copy mostly stays on its thread, so its simulator state stays
// in that core's cache (handing every copy out dynamically moved them between cores each step:
// ~15% of a HalfCheetah step on two threads); taking what is left keeps both threads busy when
// one runs slower (on this VM one of the two virtual cores at times runs ~1/3 slower while both
// are busy). Each copy is claimed once per step (claimed_), so it runs exactly once, and which
// thread runs it does not change its result. Every exception is kept in its copy's slot, so a
// task never leaves this loop early and every started generation completes.
void VectorEnv::Drain(int thread) {
  const int n = num_envs();
  auto run = [&](int i) {
    if (claimed_[i].exchange(true, std::memory_order_acq_rel)) return;  // taken already
    try {
      (*task_)(i);
    } catch (...) {
      (*errors_)[i] = std::current_exception();
    }
  };
  for (int i = thread; i < n; i += num_threads_) run(i);
  for (int k = 1; k < num_threads_; ++k) {
    const int other = (thread + k) % num_threads_;
    const int last = other + (n - 1 - other) / num_threads_ * num_threads_;  // its share's end
    for (int i = last; i >= 0; i -= num_threads_) run(i);
  }
}

void VectorEnv::WorkerLoop(int thread) {
  std::uint64_t seen = 0;
  auto idle = [&] {
    return !stopping_.load(std::memory_order_acquire) &&
           generation_.load(std::memory_order_acquire) == seen;
  };
  for (;;) {
    SpinWhile(idle);
    if (idle()) {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return !idle(); });
    }
    if (stopping_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);  // task_, errors_ were set before it
    Drain(thread);
    if (busy_workers_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);  // so that the caller cannot miss the notify
      work_done_.notify_one();
    }
  }
}

std::vector<std::exception_ptr> VectorEnv::RunOnPool(const std::function<void(int)>& task) {
  std::vector<std::exception_ptr> errors(envs_.size());
  task_ = &task;
  errors_ = &errors;
  for (int i = 0; i < num_envs(); ++i) claimed_[i].store(false, std::memory_order_relaxed);
  busy_workers_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(mutex_);  // a worker about to sleep sees it or is notified
    generation_.fetch_add(1, std::memory_order_release);  // publishes task_, errors_, counters
  }
  work_ready_.notify_all();
  Drain(0);  // the calling thread works too
  // The acquire load of the last decrement makes every worker's writes visible here.
  auto busy = [&] { return busy_workers_.load(std::memory_order_acquire) != 0; };
  SpinWhile(busy);
  if (busy()) {
    std::unique_lock<std::mutex> lock(mutex_);
    work_done_.wait(lock, [&] { return !busy(); });
  }
  task_ = nullptr;
  errors_ = nullptr;
  return errors;
}

void VectorEnv::RethrowWithIndex(int index, const std::exception_ptr& error) {
  const std::string prefix = CopyField(index) + ": ";
  try {
    std::rethrow_exception(error);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(prefix + e.what());
  } catch (const SimulationError& e) {
    throw SimulationError(prefix + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(prefix + e.what());
  } catch (...) {
    throw std::runtime_error(prefix + "unknown exception");
  }
}

Eigen::MatrixXd VectorEnv::Reset(std::optional<std::uint64_t> seed) {
  std::vector<Eigen::VectorXd> first(envs_.size());
  const std::vector<std::exception_ptr> errors = RunOnPool([&](int i) {
    // Copy i gets seed + i (Gymnasium's convention); unseeded, its generator continues.
    first[i] = envs_[i]->Reset(seed ? std::optional<std::uint64_t>(*seed + i) : std::nullopt);
  });
  for (int i = 0; i < num_envs(); ++i)
    if (errors[i]) {
      needs_reset_ = true;
      RethrowWithIndex(i, errors[i]);
    }
  const int dim = single_observation_space().dim();
  Eigen::MatrixXd observations(num_envs(), dim);
  for (int i = 0; i < num_envs(); ++i) {
    if (first[i].size() != dim)
      ThrowInvalid(CopyField(i), "Reset returned " + std::to_string(first[i].size()) +
                                     " entries (observation space has " + std::to_string(dim) +
                                     ")");
    observations.row(i) = first[i].transpose();
  }
  needs_reset_ = false;
  return observations;
}

VectorStepResult VectorEnv::Step(const Eigen::MatrixXd& actions) {
  if (needs_reset_)
    ThrowInvalid("VectorEnv", "Step needs a Reset first (after construction or a failed step)");
  const Space& action_space = single_action_space();
  if (actions.rows() != num_envs() || actions.cols() != action_space.dim())
    ThrowInvalid("VectorEnv actions", "expected a " + std::to_string(num_envs()) + "×" +
                                          std::to_string(action_space.dim()) + " matrix (got " +
                                          std::to_string(actions.rows()) + "×" +
                                          std::to_string(actions.cols()) + ")");
  // Every row is checked before any copy moves, so a bad action leaves all copies untouched.
  for (int i = 0; i < num_envs(); ++i) {
    try {
      ValidateAction(action_space, actions.row(i).transpose(), envs_[i]->id());
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(CopyField(i) + ": " + e.what());
    }
  }

  std::vector<StepResult> steps(envs_.size());
  std::vector<std::optional<Eigen::VectorXd>> final_observation(envs_.size());
  std::vector<std::optional<Info>> final_info(envs_.size());
  const std::vector<std::exception_ptr> errors = RunOnPool([&](int i) {
    StepResult& step = steps[i];
    step = envs_[i]->Step(actions.row(i).transpose());
    if (step.terminated || step.truncated) {  // same-step auto-reset
      final_observation[i] = std::move(step.observation);
      final_info[i] = std::move(step.info);
      step.info = Info{};  // the reset's info (none)
      step.observation = envs_[i]->Reset();
    }
  });
  for (int i = 0; i < num_envs(); ++i)
    if (errors[i]) {
      needs_reset_ = true;
      RethrowWithIndex(i, errors[i]);
    }

  const int dim = single_observation_space().dim();
  VectorStepResult result;
  result.observations.resize(num_envs(), dim);
  result.rewards.resize(num_envs());
  result.terminated.resize(num_envs());
  result.truncated.resize(num_envs());
  result.infos.resize(envs_.size());
  for (int i = 0; i < num_envs(); ++i) {
    if (steps[i].observation.size() != dim) {
      needs_reset_ = true;
      ThrowInvalid(CopyField(i),
                   "returned an observation of " + std::to_string(steps[i].observation.size()) +
                       " entries (observation space has " + std::to_string(dim) + ")");
    }
    result.observations.row(i) = steps[i].observation.transpose();
    result.rewards(i) = steps[i].reward;
    result.terminated(i) = steps[i].terminated;
    result.truncated(i) = steps[i].truncated;
    result.infos[i] = std::move(steps[i].info);
  }
  result.final_observation = std::move(final_observation);
  result.final_info = std::move(final_info);
  return result;
}

std::unique_ptr<VectorEnv> MakeVector(const std::string& id,
                                      int num_envs,
                                      const Options& options,
                                      const VectorEnvOptions& vector_options) {
  return std::make_unique<VectorEnv>(
      num_envs, [&](int) { return Make(id, options); }, vector_options);
}

}  // namespace mnemo::envs
