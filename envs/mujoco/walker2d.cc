#include "envs/mujoco/walker2d.h"

#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

Walker2dOptions Walker2dOptions::ForVersion(int version) {
  Walker2dOptions options;
  options.version = version;
  if (version == 5) options.xml_file = "walker2d_v5.xml";  // §3 v5: both feet friction 1.9
  return options;
}

void Walker2dOptions::Read(OptionReader& reader) {
  if (version == 5) {  // v5 constructor arguments only (Gymnasium's v4 Walker2d has neither)
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
  }
  reader.Read("forward_reward_weight", &forward_reward_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("healthy_reward", &healthy_reward);
  reader.Read("terminate_when_unhealthy", &terminate_when_unhealthy);
  reader.Read("healthy_z_range", &healthy_z_range);
  reader.Read("healthy_angle_range", &healthy_angle_range);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
}

Walker2d::Walker2d(const Walker2dOptions& options)
    : MujocoEnv(options.version == 5 ? "Walker2d-v5" : "Walker2d-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  const int dim = options.exclude_current_positions_from_observation ? 17 : 18;
  SetUnboundedObservationSpace(dim);
}

Eigen::VectorXd Walker2d::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const int skip = options_.exclude_current_positions_from_observation ? 1 : 0;
  Eigen::VectorXd obs(q.size() - skip + v.size());
  obs << q.tail(q.size() - skip), v.cwiseMax(-10.0).cwiseMin(10.0);  // qvel clipped to ±10
  return obs;
}

bool Walker2d::IsHealthy() const {
  const double z = data()->qpos[1], angle = data()->qpos[2];
  return options_.healthy_z_range.ContainsOpen(z) &&  // strict
         options_.healthy_angle_range.ContainsOpen(angle);
}

void Walker2d::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult Walker2d::StepTask(const Eigen::VectorXd& action) {
  StepResult result = StepPlanarWalker(action, options_, [this] { return IsHealthy(); });
  if (options_.version == 5)
    result.info["z_distance_from_origin"] = data()->qpos[1] - init_qpos()(1);
  return result;
}

void RegisterWalker2d() {
  RegisterMujocoVersions<Walker2d, Walker2dOptions>("Walker2d", 1000, std::nullopt);
}

}  // namespace mnemo::envs
