#include "envs/mujoco/humanoid_standup.h"

#include <algorithm>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void HumanoidStandupOptions::Read(OptionReader& reader) {
  if (version != 5) return;  // Gymnasium's HumanoidStandup-v4 takes no constructor arguments
  reader.Read("xml_file", &xml_file);
  reader.Read("frame_skip", &frame_skip);
  reader.Read("uph_cost_weight", &uph_cost_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("impact_cost_weight", &impact_cost_weight);
  reader.Read("impact_cost_range", &impact_cost_range);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
  reader.Read("include_cinert_in_observation", &include_cinert_in_observation);
  reader.Read("include_cvel_in_observation", &include_cvel_in_observation);
  reader.Read("include_qfrc_actuator_in_observation", &include_qfrc_actuator_in_observation);
  reader.Read("include_cfrc_ext_in_observation", &include_cfrc_ext_in_observation);
}

HumanoidStandup::HumanoidStandup(const HumanoidStandupOptions& options)
    : MujocoEnv(options.version == 5 ? "HumanoidStandup-v5" : "HumanoidStandup-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  if (model()->nq < 7 || model()->jnt_type[0] != mjJNT_FREE)
    ThrowInvalid(id() + " xml_file " + xml_path(), "the first joint must be a free joint");
  const bool v5 = options.version == 5;
  layout_.exclude_current_positions = !v5 || options.exclude_current_positions_from_observation;
  layout_.drop_world_rows = v5;
  layout_.include_cinert = !v5 || options.include_cinert_in_observation;
  layout_.include_cvel = !v5 || options.include_cvel_in_observation;
  layout_.include_qfrc_actuator = !v5 || options.include_qfrc_actuator_in_observation;
  layout_.include_cfrc_ext = !v5 || options.include_cfrc_ext_in_observation;
  SetUnboundedObservationSpace(HumanoidObservationSize(model(), layout_));
}

Eigen::VectorXd HumanoidStandup::Observation() const {
  return HumanoidObservation(model(), data(), layout_);
}

void HumanoidStandup::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);  // quaternion too
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult HumanoidStandup::StepTask(const Eigen::VectorXd& action) {
  DoSimulation(action);
  const double z = data()->qpos[2];
  // Height over opt.timestep, not dt (§11, §17.1 item 4).
  const double uph = options_.uph_cost_weight * (z - 0.0) / model()->opt.timestep;
  const double ctrl_cost =  // data.ctrl = the raw action (MuJoCo ≥ 2.2.1 does not clamp it)
      options_.ctrl_cost_weight *
      Eigen::Map<const Eigen::VectorXd>(data()->ctrl, model()->nu).squaredNorm();
  const double impact_cost =  // np.clip(cost, low, high); v4: min(0.5e-6 · Σ cfrc_ext², 10)
      std::min(std::max(options_.impact_cost_weight * SumSquaredCfrcExt(model(), data()),
                        options_.impact_cost_range.low),
               options_.impact_cost_range.high);
  const double alive = 1.0;

  StepResult result;
  result.observation = Observation();
  result.reward = uph - ctrl_cost - impact_cost + alive;
  result.terminated = false;
  result.info = {{"reward_linup", uph},
                 {"reward_quadctrl", -ctrl_cost},
                 {"reward_impact", -impact_cost},
                 {"reward_alive", alive}};
  if (options_.version == 5) {
    result.info["x_position"] = data()->qpos[0];
    result.info["y_position"] = data()->qpos[1];
    result.info["z_distance_from_origin"] = z - init_qpos()(2);
    for (int t = 0; t < model()->ntendon; ++t) {
      result.info["tendon_length_" + std::to_string(t)] = data()->ten_length[t];
      result.info["tendon_velocity_" + std::to_string(t)] = data()->ten_velocity[t];
    }
  }
  return result;
}

void RegisterHumanoidStandup() {
  RegisterMujocoVersions<HumanoidStandup, HumanoidStandupOptions>("HumanoidStandup", 1000,
                                                                  std::nullopt);
}

}  // namespace mnemo::envs
