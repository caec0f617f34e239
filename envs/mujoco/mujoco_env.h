// Base of the MuJoCo tasks: the runtime semantics every Gymnasium v4 MuJoCo env shares
// (specs/gymnasium-envs.md §0), written once:
//   load    the XML is compiled once per file (shared by every copy of the task, read-only);
//           init_qpos = qpos0 and init_qvel = 0 from a fresh mjData.
//   reset   mj_resetData (zeroes ctrl, warm start, cfrc_ext, …), the task's noise (ResetModel),
//           one mj_forward. The first observation therefore has cfrc_ext = 0 and
//           qfrc_actuator = 0, and noisy quaternions are not re-normalised.
//   step    ctrl ← action (raw: no clipping; MuJoCo ≥ 2.2.1 clamps internally without writing
//           back, so control costs see the raw action), frame_skip × mj_step, then one
//           mj_rnePostConstraint (fills cacc, cfrc_int, cfrc_ext). No mj_forward afterwards:
//           xpos, xipos, site_xpos, cinert, cvel, qfrc_actuator stay those of the last internal
//           evaluation ("stale kinematics"), which is what Gymnasium's rewards and observations
//           read.
// MuJoCo's fatal errors (mju_user_error) throw SimulationError instead of exiting the process; its
// warnings go to stderr (never to stdout or a log file).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "core/rng.h"
#include "envs/env.h"

namespace mnemo::envs {

// The directory of the bundled MJCF files: $MNEMO_ASSETS_DIR if set and non-empty; else the
// installed copy <executable's directory>/../share/mnemo/mujoco (`cmake --install`), if it
// exists; else the source tree's envs/mujoco/assets (compiled in).
std::string MujocoAssetsDir();
// Which of the three MujocoAssetsDir() came from, for messages: "$MNEMO_ASSETS_DIR",
// "the installation" or "the source tree".
std::string MujocoAssetsDirSource();
// `xml_file` as given if it names an existing file, else inside MujocoAssetsDir().
std::string ResolveMujocoXml(const std::string& xml_file);
// Compiles (once per resolved path) and shares the model. Throws InvalidArgument naming the file
// and carrying MuJoCo's message when the file is missing or malformed.
std::shared_ptr<const mjModel> LoadMujocoModel(const std::string& xml_file);

// The survive term of the locomotion tasks (spec §17.1 item 5): v4 pays healthy_reward whenever
// the task is healthy or terminate_when_unhealthy is set (so also on the terminating step); v5
// pays it only while healthy.
double SurviveReward(int version,
                     bool healthy,
                     bool terminate_when_unhealthy,
                     double healthy_reward);

class MujocoEnv : public Env {
 public:
  ~MujocoEnv() override;
  MujocoEnv(const MujocoEnv&) = delete;
  MujocoEnv& operator=(const MujocoEnv&) = delete;

  std::string id() const override { return id_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return model_->opt.timestep * frame_skip_; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  const mjModel* model() const { return model_.get(); }
  // This env's own copy of the model (copy-on-write: the compiled model is shared read-only by
  // every env made from the same file until one asks for a mutable copy), e.g. to change
  // opt.disableflags or solver iterations for this env alone.
  mjModel* MutableModel();
  const mjData* data() const { return data_; }
  int frame_skip() const { return frame_skip_; }
  const std::string& xml_path() const { return xml_path_; }
  Eigen::VectorXd qpos() const;
  Eigen::VectorXd qvel() const;
  const Eigen::VectorXd& init_qpos() const { return init_qpos_; }
  const Eigen::VectorXd& init_qvel() const { return init_qvel_; }
  // [qpos, qvel], as Gymnasium's state_vector().
  Eigen::VectorXd StateVector() const;
  // Writes qpos and qvel, then one mj_forward (Gymnasium's set_state); qpos stays as written
  // (quaternions are not re-normalised, see the .cc). Sizes are checked.
  void SetState(const Eigen::VectorXd& qpos, const Eigen::VectorXd& qvel);
  // The observation of the current state (what the last Reset or Step returned).
  virtual Eigen::VectorXd Observation() const = 0;

 protected:
  MujocoEnv(std::string id, const std::string& xml_file, int frame_skip);

  // The task's reset_model: draw the reset noise from rng(), call SetState.
  virtual void ResetModel() = 0;
  // The task's step after validation: usually DoSimulation(action) between reading the state it
  // needs before and after, then reward, termination and info.
  virtual StepResult StepTask(const Eigen::VectorXd& action) = 0;

  // ctrl ← action, frame_skip × mj_step, one mj_rnePostConstraint.
  void DoSimulation(const Eigen::VectorXd& action);
  // The step of the planar walkers Hopper and Walker2d (spec §2, §3), after DoSimulation:
  //   reward = forward_reward_weight · (x_after − x_before)/dt + survive − ctrl_cost_weight · Σ a²
  //   (x = qpos[0], raw action; survive per SurviveReward), terminated = terminate_when_unhealthy
  //   and not is_healthy() (read after the step); info reward_forward + reward_survive +
  //   reward_ctrl = reward, x_position, x_velocity.
  template <class WalkerOptions, class IsHealthy>
  StepResult StepPlanarWalker(const Eigen::VectorXd& action,
                              const WalkerOptions& options,
                              IsHealthy is_healthy);
  // Gymnasium's reset noise, element-wise and drawn in index order from rng():
  // x + U(−scale, scale), and x + scale · N(0, 1).
  Eigen::VectorXd PlusUniformNoise(Eigen::VectorXd x, double scale);
  Eigen::VectorXd PlusNormalNoise(Eigen::VectorXd x, double scale);
  void set_observation_space(Space space) { observation_space_ = std::move(space); }
  // Box(−inf, inf, (dim,), float64): every MuJoCo task's observation space.
  void SetUnboundedObservationSpace(int dim);
  // Throws InvalidArgument "<id> option <name>: must be >= 0 (got …)" for a negative value.
  void RequireNonNegativeOption(double value, const char* name) const;
  Rng& rng() { return rng_; }
  mjData* mutable_data() { return data_; }

 private:
  std::string id_;
  std::string xml_path_;
  std::shared_ptr<const mjModel> model_;
  mjModel* own_model_ = nullptr;  // set by MutableModel(); model_ then points to it
  mjData* data_ = nullptr;
  int frame_skip_;
  Space observation_space_, action_space_;
  Eigen::VectorXd init_qpos_, init_qvel_;
  Rng rng_{0};
};

template <class WalkerOptions, class IsHealthy>
StepResult MujocoEnv::StepPlanarWalker(const Eigen::VectorXd& action,
                                       const WalkerOptions& options,
                                       IsHealthy is_healthy) {
  const double x_before = data_->qpos[0];
  DoSimulation(action);
  const double x_after = data_->qpos[0];
  const double x_velocity = (x_after - x_before) / dt();

  const bool healthy = is_healthy();
  const double forward = options.forward_reward_weight * x_velocity;
  const double ctrl_cost = options.ctrl_cost_weight * action.squaredNorm();  // raw action
  const double survive = SurviveReward(options.version, healthy, options.terminate_when_unhealthy,
                                       options.healthy_reward);

  StepResult result;
  result.observation = Observation();
  result.reward = forward + survive - ctrl_cost;
  result.terminated = options.terminate_when_unhealthy && !healthy;
  result.info = {{"reward_forward", forward},
                 {"reward_survive", survive},
                 {"reward_ctrl", -ctrl_cost},
                 {"x_position", x_after},
                 {"x_velocity", x_velocity}};
  return result;
}

}  // namespace mnemo::envs
