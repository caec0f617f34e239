#include "envs/mujoco/inverted_double_pendulum.h"

#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void InvertedDoublePendulumOptions::Read(OptionReader& reader) {
  if (version == 5) {  // Gymnasium's v4 InvertedDoublePendulum takes no task arguments at all
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
    reader.Read("healthy_reward", &healthy_reward);
    reader.Read("reset_noise_scale", &reset_noise_scale);
  }
}

InvertedDoublePendulum::InvertedDoublePendulum(const InvertedDoublePendulumOptions& options)
    : MujocoEnv(options.version == 5 ? "InvertedDoublePendulum-v5" : "InvertedDoublePendulum-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  tip_site_ = mj_name2id(model(), mjOBJ_SITE, "tip");
  if (tip_site_ < 0) ThrowInvalid(id() + " xml_file " + xml_path(), "has no site 'tip'");
  if (model()->nq < 3 || model()->nv < 3)
    ThrowInvalid(id() + " xml_file " + xml_path(), "needs nq, nv >= 3 (slider, two hinges)");
  const int nq = model()->nq, nv = model()->nv;
  const int dim = 1 + 2 * (nq - 1) + nv + (options.version == 5 ? 1 : nv);
  SetUnboundedObservationSpace(dim);
}

Eigen::Vector3d InvertedDoublePendulum::TipPosition() const {
  return Eigen::Map<const Eigen::Vector3d>(data()->site_xpos + 3 * tip_site_);
}

Eigen::VectorXd InvertedDoublePendulum::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const Eigen::Index nq = q.size(), nv = v.size();
  const Eigen::Map<const Eigen::VectorXd> constraint(data()->qfrc_constraint, nv);  // stale (§0)
  const Eigen::Index nc = options_.version == 5 ? 1 : nv;  // v5 keeps the cart's entry only
  Eigen::VectorXd obs(1 + 2 * (nq - 1) + nv + nc);
  obs << q(0), q.tail(nq - 1).array().sin(), q.tail(nq - 1).array().cos(),
      v.cwiseMax(-10.0).cwiseMin(10.0), constraint.head(nc).cwiseMax(-10.0).cwiseMin(10.0);
  return obs;
}

void InvertedDoublePendulum::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);
  const Eigen::VectorXd v = PlusNormalNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult InvertedDoublePendulum::StepTask(const Eigen::VectorXd& action) {
  DoSimulation(action);
  const Eigen::Vector3d tip = TipPosition();  // stale: the last internal evaluation
  const double x_tip = tip(0), y_tip = tip(2);
  const double v1 = data()->qvel[1], v2 = data()->qvel[2];
  const double distance_penalty = 0.01 * x_tip * x_tip + (y_tip - 2.0) * (y_tip - 2.0);
  const double velocity_penalty = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
  const bool terminated = Terminates(y_tip);
  const double alive =
      (options_.version == 5 && terminated) ? 0.0 : options_.healthy_reward;  // v4: always

  StepResult result;
  result.observation = Observation();
  result.reward = alive - distance_penalty - velocity_penalty;
  result.terminated = terminated;
  result.info = {{"reward_survive", alive},
                 {"reward_distance", -distance_penalty},
                 {"reward_velocity", -velocity_penalty},
                 {"distance_penalty", -distance_penalty},
                 {"velocity_penalty", -velocity_penalty},
                 {"x_tip", x_tip},
                 {"y_tip", y_tip}};
  return result;
}

void RegisterInvertedDoublePendulum() {
  RegisterMujocoVersions<InvertedDoublePendulum, InvertedDoublePendulumOptions>(
      "InvertedDoublePendulum", 1000, 9100.0);
}

}  // namespace mnemo::envs
