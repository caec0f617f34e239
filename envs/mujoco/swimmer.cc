#include "envs/mujoco/swimmer.h"

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void SwimmerOptions::Read(OptionReader& reader) {
  if (version == 5) {  // v5 constructor arguments only
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
  }
  // Listed as new in v5's changelog, but Gymnasium's v4 Swimmer already accepts them (§6).
  reader.Read("forward_reward_weight", &forward_reward_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
}

Swimmer::Swimmer(const SwimmerOptions& options)
    : MujocoEnv(
          options.version == 5 ? "Swimmer-v5" : "Swimmer-v4", options.xml_file, options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  const int dim = options.exclude_current_positions_from_observation ? 8 : 10;
  SetUnboundedObservationSpace(dim);
}

Eigen::VectorXd Swimmer::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const int skip = options_.exclude_current_positions_from_observation ? 2 : 0;
  Eigen::VectorXd obs(q.size() - skip + v.size());
  obs << q.tail(q.size() - skip), v;  // qvel as it is (no clipping)
  return obs;
}

void Swimmer::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult Swimmer::StepTask(const Eigen::VectorXd& action) {
  const double x_before = data()->qpos[0], y_before = data()->qpos[1];
  DoSimulation(action);
  const double x_after = data()->qpos[0], y_after = data()->qpos[1];
  const double x_velocity = (x_after - x_before) / dt();
  const double y_velocity = (y_after - y_before) / dt();

  const double forward = options_.forward_reward_weight * x_velocity;
  const double ctrl_cost = options_.ctrl_cost_weight * action.squaredNorm();  // raw action

  StepResult result;
  result.observation = Observation();
  result.reward = forward - ctrl_cost;
  result.terminated = false;  // Swimmer never terminates
  result.info = {
      {forward_term(), forward},
      {"reward_ctrl", -ctrl_cost},
      {"x_position", x_after},
      {"y_position", y_after},
      {"distance_from_origin", std::hypot(x_after - init_qpos()(0), y_after - init_qpos()(1))},
      {"x_velocity", x_velocity},
      {"y_velocity", y_velocity}};
  return result;
}

void RegisterSwimmer() {
  RegisterMujocoVersions<Swimmer, SwimmerOptions>("Swimmer", 1000, 360.0);
}

}  // namespace mnemo::envs
