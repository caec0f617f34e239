#include "envs/mujoco/half_cheetah.h"

#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void HalfCheetahOptions::Read(OptionReader& reader) {
  if (version == 5) {  // v5 constructor arguments only (Gymnasium's v4 HalfCheetah has neither)
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
  }
  reader.Read("forward_reward_weight", &forward_reward_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
}

HalfCheetah::HalfCheetah(const HalfCheetahOptions& options)
    : MujocoEnv(options.version == 5 ? "HalfCheetah-v5" : "HalfCheetah-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  const int dim = options.exclude_current_positions_from_observation ? 17 : 18;
  SetUnboundedObservationSpace(dim);
}

Eigen::VectorXd HalfCheetah::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const int skip = options_.exclude_current_positions_from_observation ? 1 : 0;
  Eigen::VectorXd obs(q.size() - skip + v.size());
  obs << q.tail(q.size() - skip), v;  // qvel as it is (no clipping, unlike Hopper / Walker2d)
  return obs;
}

void HalfCheetah::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);  // U(±s)
  const Eigen::VectorXd v = PlusNormalNoise(init_qvel(), s);   // s · N(0, 1)
  SetState(q, v);
}

StepResult HalfCheetah::StepTask(const Eigen::VectorXd& action) {
  const double x_before = data()->qpos[0];
  DoSimulation(action);
  const double x_after = data()->qpos[0];
  const double x_velocity = (x_after - x_before) / dt();

  const double forward = options_.forward_reward_weight * x_velocity;
  const double ctrl_cost = options_.ctrl_cost_weight * action.squaredNorm();  // raw action

  StepResult result;
  result.observation = Observation();
  result.reward = forward - ctrl_cost;
  result.terminated = false;  // HalfCheetah never terminates
  result.info = {{forward_term(), forward},
                 {"reward_ctrl", -ctrl_cost},
                 {"x_position", x_after},
                 {"x_velocity", x_velocity}};
  return result;
}

void RegisterHalfCheetah() {
  RegisterMujocoVersions<HalfCheetah, HalfCheetahOptions>("HalfCheetah", 1000, 4800.0);
}

}  // namespace mnemo::envs
