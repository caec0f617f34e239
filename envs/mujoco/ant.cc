#include "envs/mujoco/ant.h"

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {
namespace {

// √(x² + y²) as numpy.linalg.norm computes it (std::hypot may round differently).
double Norm2(double x, double y) {
  return std::sqrt(x * x + y * y);
}

}  // namespace

void AntOptions::Read(OptionReader& reader) {
  reader.Read("xml_file", &xml_file);
  if (version == 5) {  // v5 constructor arguments only
    reader.Read("frame_skip", &frame_skip);
    reader.Read("forward_reward_weight", &forward_reward_weight);
    reader.Read("main_body", &main_body);
    reader.Read("include_cfrc_ext_in_observation", &include_cfrc_ext_in_observation);
  } else {  // v4 only (v5 removed it)
    reader.Read("use_contact_forces", &use_contact_forces);
  }
  reader.Read("ctrl_cost_weight", &ctrl_cost_weight);
  reader.Read("contact_cost_weight", &contact_cost_weight);
  reader.Read("healthy_reward", &healthy_reward);
  reader.Read("terminate_when_unhealthy", &terminate_when_unhealthy);
  reader.Read("healthy_z_range", &healthy_z_range);
  reader.Read("contact_force_range", &contact_force_range);
  reader.Read("reset_noise_scale", &reset_noise_scale);
  reader.Read("exclude_current_positions_from_observation",
              &exclude_current_positions_from_observation);
}

Ant::Ant(const AntOptions& options)
    : MujocoEnv(options.version == 5 ? "Ant-v5" : "Ant-v4", options.xml_file, options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  if (options.contact_force_range.low > options.contact_force_range.high)
    ThrowInvalid(id() + " option contact_force_range",
                 "low must be <= high (got " + FormatNumber(options.contact_force_range.low) +
                     ", " + FormatNumber(options.contact_force_range.high) + ")");
  if (options.main_body < 0 || options.main_body >= model()->nbody)
    ThrowInvalid(id() + " option main_body", "must be a body id in [0, " +
                                                 std::to_string(model()->nbody) + ") (got " +
                                                 std::to_string(options.main_body) + ")");
  SetUnboundedObservationSpace(static_cast<int>(Observation().size()));
}

Eigen::VectorXd Ant::ContactForces() const {
  const Eigen::Index n = 6 * model()->nbody;
  return Eigen::Map<const Eigen::VectorXd>(data()->cfrc_ext, n)
      .cwiseMax(options_.contact_force_range.low)
      .cwiseMin(options_.contact_force_range.high);
}

Eigen::VectorXd Ant::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const Eigen::Index skip = options_.exclude_current_positions_from_observation ? 2 : 0;
  Eigen::VectorXd contact;
  if (options_.version == 5) {
    if (options_.include_cfrc_ext_in_observation)
      contact = ContactForces().tail(6 * (model()->nbody - 1));
  } else if (options_.use_contact_forces) {
    contact = ContactForces();
  }
  Eigen::VectorXd obs(q.size() - skip + v.size() + contact.size());
  obs << q.tail(q.size() - skip), v, contact;
  return obs;
}

bool Ant::IsHealthy() const {
  const Eigen::VectorXd state = StateVector();
  if (!state.allFinite()) return false;
  const double z = state(2);
  return options_.healthy_z_range.ContainsClosed(z);  // inclusive
}

void Ant::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);  // quaternion too
  const Eigen::VectorXd v = PlusNormalNoise(init_qvel(), s);
  SetState(q, v);  // one mj_forward; the noisy quaternion stays in qpos (mujoco_env.h)
}

StepResult Ant::StepTask(const Eigen::VectorXd& action) {
  const int body = options_.main_body;
  // Body xpos as the previous step (or the reset's mj_forward) left it.
  const double x_before = data()->xpos[3 * body], y_before = data()->xpos[3 * body + 1];
  DoSimulation(action);
  // Stale: the kinematics of the last internal RK4 evaluation, not of the final qpos.
  const double x_after = data()->xpos[3 * body], y_after = data()->xpos[3 * body + 1];
  const double x_velocity = (x_after - x_before) / dt(), y_velocity = (y_after - y_before) / dt();

  const bool healthy = IsHealthy();
  const double forward =
      (options_.version == 5 ? options_.forward_reward_weight : 1.0) * x_velocity;
  const double survive = SurviveReward(options_.version, healthy, options_.terminate_when_unhealthy,
                                       options_.healthy_reward);
  const double ctrl_cost = options_.ctrl_cost_weight * action.squaredNorm();  // raw action

  StepResult result;
  result.observation = Observation();
  result.reward = forward + survive - ctrl_cost;
  result.terminated = options_.terminate_when_unhealthy && !healthy;
  result.info = {{"reward_forward", forward},
                 {"reward_survive", survive},
                 {"reward_ctrl", -ctrl_cost},
                 {"x_velocity", x_velocity},
                 {"y_velocity", y_velocity}};
  if (ContactCostInReward()) {
    const double contact_cost = options_.contact_cost_weight * ContactForces().squaredNorm();
    result.reward -= contact_cost;
    result.info["reward_contact"] = -contact_cost;
  }
  if (options_.version == 5) {
    const double x = data()->qpos[0], y = data()->qpos[1];
    result.info["x_position"] = x;
    result.info["y_position"] = y;
    result.info["distance_from_origin"] = Norm2(x - init_qpos()(0), y - init_qpos()(1));
  } else {
    result.info["x_position"] = x_after;
    result.info["y_position"] = y_after;
    result.info["distance_from_origin"] = Norm2(x_after, y_after);
    result.info["forward_reward"] = forward;
  }
  return result;
}

void RegisterAnt() {
  RegisterMujocoVersions<Ant, AntOptions>("Ant", 1000, 6000.0);
}

}  // namespace mnemo::envs
