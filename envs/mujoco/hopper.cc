#include "envs/mujoco/hopper.h"

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void HopperOptions::Read(OptionReader& reader) {
  if (version == 5) {  // v5 constructor arguments only (Gymnasium's v4 Hopper has neither)
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
  }
  reader.Read("forward_reward_weight", &forward_reward_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("healthy_reward", &healthy_reward);
  reader.Read("terminate_when_unhealthy", &terminate_when_unhealthy);
  reader.Read("healthy_state_range", &healthy_state_range);
  reader.Read("healthy_z_range", &healthy_z_range);
  reader.Read("healthy_angle_range", &healthy_angle_range);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
}

Hopper::Hopper(const HopperOptions& options)
    : MujocoEnv(
          options.version == 5 ? "Hopper-v5" : "Hopper-v4", options.xml_file, options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  const int dim = options.exclude_current_positions_from_observation ? 11 : 12;
  SetUnboundedObservationSpace(dim);
}

Eigen::VectorXd Hopper::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const int skip = options_.exclude_current_positions_from_observation ? 1 : 0;
  Eigen::VectorXd obs(q.size() - skip + v.size());
  obs << q.tail(q.size() - skip), v.cwiseMax(-10.0).cwiseMin(10.0);  // qvel clipped to ±10
  return obs;
}

bool Hopper::IsHealthy() const {
  const Eigen::VectorXd state = StateVector();
  const double z = state(1), angle = state(2);
  for (Eigen::Index i = 2; i < state.size(); ++i)
    if (!options_.healthy_state_range.ContainsOpen(state(i))) return false;  // strict
  return options_.healthy_z_range.ContainsOpen(z) &&
         options_.healthy_angle_range.ContainsOpen(angle);
}

void Hopper::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult Hopper::StepTask(const Eigen::VectorXd& action) {
  return StepPlanarWalker(action, options_, [this] { return IsHealthy(); });
}

void RegisterHopper() {
  RegisterMujocoVersions<Hopper, HopperOptions>("Hopper", 1000, 3800.0);
}

}  // namespace mnemo::envs
