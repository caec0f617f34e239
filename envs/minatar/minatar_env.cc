#include "envs/minatar/minatar_env.h"

#include <cmath>
#include <utility>

#include "core/errors.h"
#include "envs/registry.h"

namespace mnemo::envs {

void MinAtarOptions::Read(OptionReader& reader) {
  reader.Read("sticky_action_prob", &sticky_action_prob);
  reader.Read("difficulty_ramping", &difficulty_ramping);
}

void MinAtarOptions::Validate(const std::string& env_id) const {
  if (version != 0 && version != 1)
    ThrowInvalid(env_id + " version", "must be 0 or 1 (got " + std::to_string(version) + ")");
  RequireInRange(sticky_action_prob, 0.0, 1.0, env_id + " option sticky_action_prob");
}

MinAtarEnv::MinAtarEnv(std::unique_ptr<minatar::Game> game, const MinAtarOptions& options)
    : game_(std::move(game)), options_(options) {
  MNEMO_CHECK(game_ != nullptr);
  id_ = "MinAtar/" + game_->id_name() + "-v" + std::to_string(options.version);
  options_.Validate(id_);
  observation_space_ = Space::Box(minatar::kGridSize * minatar::kGridSize * game_->num_channels(),
                                  0.0, 1.0, DType::kFloat32);
  action_space_ =
      Space::Discrete(options.version == 0 ? minatar::kNumActions
                                           : static_cast<int>(game_->minimal_action_set().size()));
}

// The vector is the one allocation the Env interface needs; the game writes its 1.0 entries
// straight into it (Game::ObserveInto), with no Grid in between.
Eigen::VectorXd MinAtarEnv::Observation() const {
  Eigen::VectorXd obs = Eigen::VectorXd::Zero(observation_space_.dim());
  game_->ObserveInto(obs.data());
  return obs;
}

Eigen::VectorXd MinAtarEnv::Reset(std::optional<std::uint64_t> seed) {
  if (seed) {
    rng_.Seed(*seed, (id_ + " seed").c_str());
  } else if (!seeded_) {
    rng_.Seed(0);
  }
  seeded_ = true;
  game_->Reset(rng_);
  return Observation();
}

StepResult MinAtarEnv::Step(const Eigen::VectorXd& action) {
  // Before any draw. The inline test is ValidateAction's condition for a Discrete space (one
  // finite integer in [0, n)); ValidateAction itself, which builds its field name as a string on
  // every call, runs only when that test fails, to throw its message.
  const double a = action.size() == 1 ? action(0) : -1.0;
  if (!(a >= 0.0 && a < static_cast<double>(action_space_.n()) && a == std::floor(a)))
    ValidateAction(action_space_, action, id_);
  if (!seeded_) ThrowInvalid(id_ + " Step", "called before the first Reset");
  const int index = static_cast<int>(action(0));
  int executed = options_.version == 0 ? index : game_->minimal_action_set()[index];
  if (rng_.RandomSample() < options_.sticky_action_prob) executed = last_action_;
  last_action_ = executed;
  StepResult result;
  result.reward = static_cast<double>(game_->Act(executed, rng_));
  result.terminated = game_->terminal();
  result.observation = Observation();
  return result;
}

void RegisterMinAtarGame(const std::string& id_name,
                         const std::function<std::unique_ptr<minatar::Game>(bool)>& make) {
  for (int version : {0, 1}) {
    RegisterEnv({"MinAtar/" + id_name + "-v" + std::to_string(version), 0, std::nullopt, "minatar",
                 [make, version](OptionReader& reader) -> std::unique_ptr<Env> {
                   MinAtarOptions options;
                   options.version = version;
                   options.Read(reader);
                   return std::make_unique<MinAtarEnv>(make(options.difficulty_ramping), options);
                 }});
  }
}

}  // namespace mnemo::envs
