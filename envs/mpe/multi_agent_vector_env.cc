#include "envs/mpe/multi_agent_vector_env.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

std::string MpeCopyField(int index) {
  return "MultiAgentVectorEnv copy " + std::to_string(index);
}

bool MpeSameSpace(const Space& a, const Space& b) {
  return a.kind() == b.kind() && a.dtype() == b.dtype() && a.n() == b.n() && a.dim() == b.dim() &&
         a.low() == b.low() && a.high() == b.high();
}

}  // namespace

MultiAgentVectorEnv::MultiAgentVectorEnv(int num_envs,
                                         const Factory& factory,
                                         const MultiAgentVectorEnvOptions& options)
    : options_(options) {
  if (num_envs <= 0)
    ThrowInvalid("MultiAgentVectorEnv.num_envs",
                 "must be positive (got " + std::to_string(num_envs) + ")");
  if (options.num_threads < 0)
    ThrowInvalid("MultiAgentVectorEnv.num_threads",
                 "must be >= 0 (got " + std::to_string(options.num_threads) + ")");
  envs_.reserve(num_envs);
  for (int e = 0; e < num_envs; ++e) {
    std::unique_ptr<MultiAgentEnv> env = factory(e);
    if (env == nullptr) ThrowInvalid(MpeCopyField(e), "the factory returned no env");
    if (e > 0) {
      bool same = env->num_agents() == envs_[0]->num_agents() &&
                  MpeSameSpace(env->state_space(), envs_[0]->state_space());
      for (int i = 0; same && i < env->num_agents(); ++i)
        same = MpeSameSpace(env->observation_space(i), envs_[0]->observation_space(i)) &&
               MpeSameSpace(env->action_space(i), envs_[0]->action_space(i));
      if (!same)
        ThrowInvalid(MpeCopyField(e), "agents or spaces differ from copy 0's (" + env->id() +
                                          " with " + std::to_string(env->num_agents()) +
                                          " agents vs " + envs_[0]->id() + " with " +
                                          std::to_string(envs_[0]->num_agents()) + ")");
    }
    envs_.push_back(std::move(env));
  }
  const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  num_threads_ = std::min(num_envs, options.num_threads == 0 ? hardware : options.num_threads);
  workers_.reserve(num_threads_ - 1);
  for (int t = 1; t < num_threads_; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
}

MultiAgentVectorEnv::~MultiAgentVectorEnv() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

MultiAgentEnv& MultiAgentVectorEnv::env(int index) {
  if (index < 0 || index >= num_envs())
    ThrowInvalid("MultiAgentVectorEnv.env", "index " + std::to_string(index) + " not in [0, " +
                                                std::to_string(num_envs()) + ")");
  return *envs_[index];
}

// Thread t runs copies t, t + T, … (its fixed share); every exception stays in its copy's slot.
void MultiAgentVectorEnv::RunShare(int thread) {
  for (int e = thread; e < num_envs(); e += num_threads_) {
    try {
      (*task_)(e);
    } catch (...) {
      (*errors_)[e] = std::current_exception();
    }
  }
}

void MultiAgentVectorEnv::WorkerLoop(int thread) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    RunShare(thread);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--busy_workers_ == 0) work_done_.notify_one();
    }
  }
}

std::vector<std::exception_ptr> MultiAgentVectorEnv::RunOnPool(
    const std::function<void(int)>& task) {
  std::vector<std::exception_ptr> errors(envs_.size());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &task;
    errors_ = &errors;
    busy_workers_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  work_ready_.notify_all();
  RunShare(0);  // the calling thread takes share 0
  {
    std::unique_lock<std::mutex> lock(mutex_);
    work_done_.wait(lock, [&] { return busy_workers_ == 0; });
    task_ = nullptr;
    errors_ = nullptr;
  }
  return errors;
}

void MultiAgentVectorEnv::RethrowWithIndex(int index, const std::exception_ptr& error) {
  const std::string prefix = MpeCopyField(index) + ": ";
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

MultiAgentVectorEnv::ResetResult MultiAgentVectorEnv::Reset(std::optional<std::uint64_t> seed) {
  const int m = num_envs(), n = num_agents();
  std::vector<std::vector<Eigen::VectorXd>> first(m);
  std::vector<Eigen::VectorXd> states(m);
  const std::vector<std::exception_ptr> errors = RunOnPool([&](int e) {
    std::optional<std::uint64_t> copy_seed;
    if (seed) copy_seed = *seed + options_.seed_stride * static_cast<std::uint64_t>(e);
    first[e] = envs_[e]->Reset(copy_seed);
    states[e] = envs_[e]->State();
  });
  for (int e = 0; e < m; ++e)
    if (errors[e]) {
      needs_reset_ = true;
      RethrowWithIndex(e, errors[e]);
    }
  ResetResult result;
  result.observations.resize(n);
  for (int i = 0; i < n; ++i) {
    result.observations[i].resize(m, envs_[0]->observation_space(i).dim());
    for (int e = 0; e < m; ++e) result.observations[i].row(e) = first[e][i].transpose();
  }
  result.states.resize(m, envs_[0]->state_space().dim());
  for (int e = 0; e < m; ++e) result.states.row(e) = states[e].transpose();
  needs_reset_ = false;
  return result;
}

MultiAgentVectorStepResult MultiAgentVectorEnv::Step(const std::vector<Eigen::MatrixXd>& actions) {
  if (needs_reset_)
    ThrowInvalid("MultiAgentVectorEnv.Step", "call Reset first (after construction or a failure)");
  const int m = num_envs(), n = num_agents();
  if (static_cast<int>(actions.size()) != n)
    ThrowInvalid("MultiAgentVectorEnv actions", "needs one matrix per agent: " + std::to_string(n) +
                                                    " (got " + std::to_string(actions.size()) +
                                                    ")");
  for (int i = 0; i < n; ++i) {
    const int dim = envs_[0]->action_space(i).dim();
    if (actions[i].rows() != m || actions[i].cols() != dim)
      ThrowInvalid("MultiAgentVectorEnv actions[" + std::to_string(i) + "]",
                   "expected " + std::to_string(m) + " x " + std::to_string(dim) + " (got " +
                       std::to_string(actions[i].rows()) + " x " +
                       std::to_string(actions[i].cols()) + ")");
  }
  std::vector<std::vector<Eigen::VectorXd>> per_copy(m, std::vector<Eigen::VectorXd>(n));
  for (int e = 0; e < m; ++e) {
    for (int i = 0; i < n; ++i) per_copy[e][i] = actions[i].row(e).transpose();
    try {
      ValidateMultiAgentActions(*envs_[e], per_copy[e]);
    } catch (const InvalidArgument& error) {
      throw InvalidArgument(MpeCopyField(e) + ": " + error.what());
    }
  }
  std::vector<MultiAgentStepResult> steps(m);
  std::vector<std::optional<std::vector<Eigen::VectorXd>>> finals(m);
  std::vector<Eigen::VectorXd> states(m);
  const std::vector<std::exception_ptr> errors = RunOnPool([&](int e) {
    steps[e] = envs_[e]->Step(per_copy[e]);
    if (steps[e].done()) {  // the MAPPO worker: reset at once, return the new episode's rows
      finals[e] = std::move(steps[e].observations);
      steps[e].observations = envs_[e]->Reset();
    }
    states[e] = envs_[e]->State();
  });
  for (int e = 0; e < m; ++e)
    if (errors[e]) {
      needs_reset_ = true;
      RethrowWithIndex(e, errors[e]);
    }
  MultiAgentVectorStepResult result;
  result.observations.resize(n);
  for (int i = 0; i < n; ++i) {
    result.observations[i].resize(m, envs_[0]->observation_space(i).dim());
    for (int e = 0; e < m; ++e)
      result.observations[i].row(e) = steps[e].observations[i].transpose();
  }
  result.states.resize(m, envs_[0]->state_space().dim());
  result.rewards.resize(m, n);
  result.terminated.resize(m);
  result.truncated.resize(m);
  result.infos.resize(m);
  for (int e = 0; e < m; ++e) {
    result.states.row(e) = states[e].transpose();
    result.rewards.row(e) = steps[e].rewards.transpose();
    result.terminated(e) = steps[e].terminated;
    result.truncated(e) = steps[e].truncated;
    result.infos[e] = std::move(steps[e].info);
  }
  result.final_observations = std::move(finals);
  return result;
}

}  // namespace mnemo::envs
