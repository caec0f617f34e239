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

}  // namespace

MultiAgentVectorEnv::MultiAgentVectorEnv(int num_envs,
                                         const Factory& factory,
                                         const MultiAgentVectorEnvOptions& options)
    : options_(options) {
  if (num_envs <= 0)
    ThrowInvalid("MultiAgentVectorEnv.num_envs",
                 "must be positive (got " + std::to_string(num_envs) + ")");
  const int threads =
      ResolveThreadCount(options.num_threads, num_envs, "MultiAgentVectorEnv.num_threads");
  envs_.reserve(num_envs);
  for (int e = 0; e < num_envs; ++e) {
    std::unique_ptr<MultiAgentEnv> env = factory(e);
    if (env == nullptr) ThrowInvalid(MpeCopyField(e), "the factory returned no env");
    if (e > 0) {
      bool same = env->num_agents() == envs_[0]->num_agents() &&
                  SameSpace(env->state_space(), envs_[0]->state_space());
      for (int i = 0; same && i < env->num_agents(); ++i)
        same = SameSpace(env->observation_space(i), envs_[0]->observation_space(i)) &&
               SameSpace(env->action_space(i), envs_[0]->action_space(i));
      if (!same)
        ThrowInvalid(MpeCopyField(e), "agents or spaces differ from copy 0's (" + env->id() +
                                          " with " + std::to_string(env->num_agents()) +
                                          " agents vs " + envs_[0]->id() + " with " +
                                          std::to_string(envs_[0]->num_agents()) + ")");
    }
    envs_.push_back(std::move(env));
  }
  pool_ = std::make_unique<CopyPool>(num_envs, threads);
}

MultiAgentVectorEnv::~MultiAgentVectorEnv() = default;

MultiAgentEnv& MultiAgentVectorEnv::env(int index) {
  if (index < 0 || index >= num_envs())
    ThrowInvalid("MultiAgentVectorEnv.env", "index " + std::to_string(index) + " not in [0, " +
                                                std::to_string(num_envs()) + ")");
  return *envs_[index];
}

void MultiAgentVectorEnv::RethrowWithIndex(int index, const std::exception_ptr& error) {
  RethrowWithPrefix(MpeCopyField(index), error);
}

MultiAgentVectorEnv::ResetResult MultiAgentVectorEnv::Reset(std::optional<std::uint64_t> seed) {
  const int m = num_envs(), n = num_agents();
  std::vector<std::vector<Eigen::VectorXd>> first(m);
  std::vector<Eigen::VectorXd> states(m);
  const std::vector<std::exception_ptr> errors = pool_->Run([&](int e) {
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
  const std::vector<std::exception_ptr> errors = pool_->Run([&](int e) {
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
