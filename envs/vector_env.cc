#include "envs/vector_env.h"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <utility>

#include "core/errors.h"
#include "envs/registry.h"

namespace mnemo::envs {
namespace {

std::string CopyField(int index) {
  return "VectorEnv copy " + std::to_string(index);
}

}  // namespace

VectorEnv::VectorEnv(int num_envs, const Factory& factory, const VectorEnvOptions& options) {
  if (num_envs <= 0)
    ThrowInvalid("VectorEnv.num_envs", "must be positive (got " + std::to_string(num_envs) + ")");
  const int threads = ResolveThreadCount(options.num_threads, num_envs, "VectorEnv.num_threads");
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
  pool_ = std::make_unique<CopyPool>(num_envs, threads);
}

VectorEnv::~VectorEnv() = default;

Env& VectorEnv::env(int index) {
  if (index < 0 || index >= num_envs())
    ThrowInvalid("VectorEnv.env", "index " + std::to_string(index) + " not in [0, " +
                                      std::to_string(num_envs()) + ")");
  return *envs_[index];
}

void VectorEnv::RethrowWithIndex(int index, const std::exception_ptr& error) {
  RethrowWithPrefix(CopyField(index), error);
}

Eigen::MatrixXd VectorEnv::Reset(std::optional<std::uint64_t> seed) {
  std::vector<Eigen::VectorXd> first(envs_.size());
  const std::vector<std::exception_ptr> errors = pool_->Run([&](int i) {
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
  const std::vector<std::exception_ptr> errors = pool_->Run([&](int i) {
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
