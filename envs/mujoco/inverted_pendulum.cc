#include "envs/mujoco/inverted_pendulum.h"

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/mujoco/register_versions.h"

namespace mnemo::envs {

void InvertedPendulumOptions::Read(OptionReader& reader) {
  if (version == 5) {  // Gymnasium's v4 InvertedPendulum takes no task arguments at all
    reader.Read("xml_file", &xml_file);
    reader.Read("frame_skip", &frame_skip);
    reader.Read("reset_noise_scale", &reset_noise_scale);
  }
}

InvertedPendulum::InvertedPendulum(const InvertedPendulumOptions& options)
    : MujocoEnv(options.version == 5 ? "InvertedPendulum-v5" : "InvertedPendulum-v4",
                options.xml_file,
                options.frame_skip),
      options_(options) {
  RequireNonNegativeOption(options.reset_noise_scale, "reset_noise_scale");
  if (model()->nq < 2)
    ThrowInvalid(id() + " xml_file " + xml_path(), "needs nq >= 2 (slider, then hinge)");
  SetUnboundedObservationSpace(model()->nq + model()->nv);
}

Eigen::VectorXd InvertedPendulum::Observation() const {
  return StateVector();
}

bool InvertedPendulum::Terminates(const Eigen::VectorXd& observation) {
  return !observation.allFinite() || std::abs(observation(1)) > 0.2;  // strict
}

void InvertedPendulum::ResetModel() {
  const double s = options_.reset_noise_scale;
  const Eigen::VectorXd q = PlusUniformNoise(init_qpos(), s);
  const Eigen::VectorXd v = PlusUniformNoise(init_qvel(), s);
  SetState(q, v);
}

StepResult InvertedPendulum::StepTask(const Eigen::VectorXd& action) {
  DoSimulation(action);
  StepResult result;
  result.observation = Observation();
  result.terminated = Terminates(result.observation);
  result.reward = (options_.version == 5 && result.terminated) ? 0.0 : 1.0;
  result.info = {{"reward_survive", result.reward}};
  return result;
}

void RegisterInvertedPendulum() {
  RegisterMujocoVersions<InvertedPendulum, InvertedPendulumOptions>("InvertedPendulum", 1000,
                                                                    950.0);
}

}  // namespace mnemo::envs
