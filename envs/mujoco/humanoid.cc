#include "envs/mujoco/humanoid.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

int HumanoidObservationSize(const mjModel* m, const HumanoidObservationLayout& layout) {
  const int rows = layout.drop_world_rows ? m->nbody - 1 : m->nbody;
  int size = (layout.exclude_current_positions ? m->nq - 2 : m->nq) + m->nv;
  if (layout.include_cinert) size += 10 * rows;
  if (layout.include_cvel) size += 6 * rows;
  if (layout.include_qfrc_actuator) size += layout.drop_world_rows ? m->nv - 6 : m->nv;
  if (layout.include_cfrc_ext) size += 6 * rows;
  return size;
}

Eigen::VectorXd HumanoidObservation(const mjModel* m,
                                    const mjData* d,
                                    const HumanoidObservationLayout& layout) {
  Eigen::VectorXd obs(HumanoidObservationSize(m, layout));
  Eigen::Index at = 0;
  const auto append = [&](const mjtNum* values, int count) {
    obs.segment(at, count) = Eigen::Map<const Eigen::VectorXd>(values, count);
    at += count;
  };
  const int skip_q = layout.exclude_current_positions ? 2 : 0;
  const int first_row = layout.drop_world_rows ? 1 : 0;  // body 0 is the world
  const int rows = m->nbody - first_row;
  append(d->qpos + skip_q, m->nq - skip_q);
  append(d->qvel, m->nv);
  if (layout.include_cinert) append(d->cinert + 10 * first_row, 10 * rows);
  if (layout.include_cvel) append(d->cvel + 6 * first_row, 6 * rows);
  if (layout.include_qfrc_actuator) {
    const int skip_free = layout.drop_world_rows ? 6 : 0;  // the free joint's 6 dofs (always 0)
    append(d->qfrc_actuator + skip_free, m->nv - skip_free);
  }
  if (layout.include_cfrc_ext) append(d->cfrc_ext + 6 * first_row, 6 * rows);
  return obs;
}

Eigen::Vector3d HumanoidMassCenter(const mjModel* m, const mjData* d) {
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (int b = 0; b < m->nbody; ++b) {
    weighted += m->body_mass[b] * Eigen::Map<const Eigen::Vector3d>(d->xipos + 3 * b);
    mass += m->body_mass[b];
  }
  return weighted / mass;
}

double SumSquaredCfrcExt(const mjModel* m, const mjData* d) {
  return Eigen::Map<const Eigen::VectorXd>(d->cfrc_ext, 6 * m->nbody).squaredNorm();
}

void HumanoidOptions::Read(OptionReader& reader) {
  if (version == 5) {  // v5 constructor arguments only
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
  }
  reader.Read("forward_reward_weight", &forward_reward_weight);
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  if (version == 5) {
    reader.Read("contact_cost_weight", &contact_cost_weight);
    reader.Read("contact_cost_range", &contact_cost_range);
  }
  reader.Read("healthy_reward", &healthy_reward);
  reader.Read("terminate_when_unhealthy", &terminate_when_unhealthy);
  reader.Read("healthy_z_range", &healthy_z_range);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
  if (version == 5) {
    reader.Read("include_cinert_in_observation", &include_cinert_in_observation);
    reader.Read("include_cvel_in_observation", &include_cvel_in_observation);
    reader.Read("include_qfrc_actuator_in_observation", &include_qfrc_actuator_in_observation);
    reader.Read("include_cfrc_ext_in_observation", &include_cfrc_ext_in_observation);
  }
}

Humanoid::Humanoid(const HumanoidOptions& options)
    : MujocoEnv(options.version == 5 ? "Humanoid-v5" : "Humanoid-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  if (model()->nq < 7 || model()->jnt_type[0] != mjJNT_FREE)
    ThrowInvalid(id() + " xml_file " + xml_path(), "the first joint must be a free joint");
  const bool v5 = options.version == 5;
  layout_.exclude_current_positions = options.exclude_current_positions_from_observation;
  layout_.drop_world_rows = v5;
  // v4 always observes all four blocks (the include_* flags are v5 arguments).
  layout_.include_cinert = !v5 || options.include_cinert_in_observation;
  layout_.include_cvel = !v5 || options.include_cvel_in_observation;
  layout_.include_qfrc_actuator = !v5 || options.include_qfrc_actuator_in_observation;
  layout_.include_cfrc_ext = !v5 || options.include_cfrc_ext_in_observation;
  SetUnboundedObservationSpace(HumanoidObservationSize(model(), layout_));
}

Eigen::VectorXd Humanoid::Observation() const {
  return HumanoidObservation(model(), data(), layout_);
}

bool Humanoid::IsHealthy() const {
  const double z = data()->qpos[2];
  return options_.healthy_z_range.ContainsOpen(z);  // strict
}

void Humanoid::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);  // quaternion too
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult Humanoid::StepTask(const Eigen::VectorXd& action) {
  const Eigen::Vector3d c_before = HumanoidMassCenter(model(), data());  // stale xipos
  DoSimulation(action);
  const Eigen::Vector3d c_after = HumanoidMassCenter(model(), data());  // stale xipos
  const Eigen::Vector2d velocity = (c_after - c_before).head<2>() / dt();

  const bool v5 = options_.version == 5;
  const bool healthy = IsHealthy();
  const double forward = options_.forward_reward_weight * velocity.x();
  const double ctrl_cost =  // data.ctrl = the raw action (MuJoCo ≥ 2.2.1 does not clamp it)
      options_.ctrl_cost_weight *
      Eigen::Map<const Eigen::VectorXd>(data()->ctrl, model()->nu).squaredNorm();
  const double survive = SurviveReward(v5 ? 5 : 4, healthy, options_.terminate_when_unhealthy,
                                       options_.healthy_reward);
  double contact_cost = 0.0;  // v4 has none
  if (v5)                     // np.clip(cost, low, high)
    contact_cost =
        std::min(std::max(options_.contact_cost_weight * SumSquaredCfrcExt(model(), data()),
                          options_.contact_cost_range.low),
                 options_.contact_cost_range.high);

  StepResult result;
  result.observation = Observation();
  result.reward = forward + survive - ctrl_cost - contact_cost;
  result.terminated = options_.terminate_when_unhealthy && !healthy;
  if (!v5) {
    result.info = {{"reward_linvel", forward},
                   {"reward_quadctrl", -ctrl_cost},
                   {"reward_alive", survive},
                   {"forward_reward", forward},
                   {"x_position", c_after.x()},
                   {"y_position", c_after.y()},
                   {"distance_from_origin", c_after.head<2>().norm()},
                   {"x_velocity", velocity.x()},
                   {"y_velocity", velocity.y()}};
  } else {
    const double x = data()->qpos[0], y = data()->qpos[1];
    result.info = {{"reward_forward", forward},
                   {"reward_survive", survive},
                   {"reward_ctrl", -ctrl_cost},
                   {"reward_contact", -contact_cost},
                   {"x_position", x},
                   {"y_position", y},
                   {"distance_from_origin", std::hypot(x - init_qpos()(0), y - init_qpos()(1))},
                   {"x_velocity", velocity.x()},
                   {"y_velocity", velocity.y()}};
    for (int t = 0; t < model()->ntendon; ++t) {
      result.info["tendon_length_" + std::to_string(t)] = data()->ten_length[t];
      result.info["tendon_velocity_" + std::to_string(t)] = data()->ten_velocity[t];
    }
  }
  return result;
}

void RegisterHumanoid() {
  RegisterMujocoVersions<Humanoid, HumanoidOptions>("Humanoid", 1000, std::nullopt);
}

}  // namespace mnemo::envs
