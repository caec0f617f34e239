#include "envs/mujoco/reacher.h"

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void ReacherOptions::Read(OptionReader& reader) {
  if (version == 5) {  // Gymnasium's v4 Reacher takes no task arguments at all
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
    reader.Read("reward_dist_weight", &reward_dist_weight);
    reader.Read("reward_control_weight", &reward_control_weight);
  }
}

namespace {

int RequireBody(const mjModel* m, const char* name, const std::string& id, const std::string& xml) {
  const int body = mj_name2id(m, mjOBJ_BODY, name);
  if (body < 0) ThrowInvalid(id + " xml_file " + xml, std::string("has no body '") + name + "'");
  return body;
}

}  // namespace

Reacher::Reacher(const ReacherOptions& options)
    : MujocoEnv(
          options.version == 5 ? "Reacher-v5" : "Reacher-v4", options.xml_file, options.frame_skip),
      options_(options) {
  fingertip_body_ = RequireBody(model(), "fingertip", id(), xml_path());
  target_body_ = RequireBody(model(), "target", id(), xml_path());
  if (model()->nq < 4 || model()->nv < 4)
    ThrowInvalid(id() + " xml_file " + xml_path(), "needs nq, nv >= 4 (arm joints, then target)");
  const int dim = 4 + (model()->nq - 2) + 2 + (options.version == 5 ? 2 : 3);
  SetUnboundedObservationSpace(dim);
}

Eigen::Vector3d Reacher::FingertipToTarget() const {
  const mjtNum* xpos = data()->xpos;
  return Eigen::Map<const Eigen::Vector3d>(xpos + 3 * fingertip_body_) -
         Eigen::Map<const Eigen::Vector3d>(xpos + 3 * target_body_);
}

Eigen::VectorXd Reacher::Observation() const {
  const Eigen::VectorXd q = qpos(), v = qvel();
  const Eigen::Vector3d diff = FingertipToTarget();
  const Eigen::Index rest = q.size() - 2;
  const int diff_dim = options_.version == 5 ? 2 : 3;  // v5 drops the (always 0) z
  Eigen::VectorXd obs(4 + rest + 2 + diff_dim);
  obs << q.head(2).array().cos(), q.head(2).array().sin(), q.tail(rest), v.head(2),
      diff.head(diff_dim);
  return obs;
}

void Reacher::ResetModel() {
  Eigen::VectorXd q = PlusUniformNoise(init_qpos(), 0.1);
  double gx = 0.0, gy = 0.0;
  do {  // uniform on the open disc of radius 0.2, by rejection from the square
    gx = rng().Uniform(-0.2, 0.2);
    gy = rng().Uniform(-0.2, 0.2);
  } while (!(std::sqrt(gx * gx + gy * gy) < 0.2));
  q(q.size() - 2) = gx;  // the target's slides: qpos[2:4]
  q(q.size() - 1) = gy;
  Eigen::VectorXd v = PlusUniformNoise(init_qvel(), 0.005);
  v.tail(2).setZero();  // the target does not move
  SetState(q, v);
}

StepResult Reacher::StepTask(const Eigen::VectorXd& action) {
  double distance = 0.0;
  if (options_.version == 4) {
    distance = FingertipToTarget().norm();  // before the step (§17.1.6)
    DoSimulation(action);
  } else {
    DoSimulation(action);
    distance = FingertipToTarget().norm();  // after the step, stale xpos (§0)
  }
  const double dist_reward = -options_.reward_dist_weight * distance;
  const double ctrl_reward = -options_.reward_control_weight * action.squaredNorm();  // raw

  StepResult result;
  result.observation = Observation();
  result.reward = dist_reward + ctrl_reward;
  result.terminated = false;
  result.info = {
      {"reward_dist", dist_reward}, {"reward_ctrl", ctrl_reward}, {"distance", distance}};
  return result;
}

void RegisterReacher() {
  RegisterMujocoVersions<Reacher, ReacherOptions>("Reacher", 50, -3.75);
}

}  // namespace mnemo::envs
