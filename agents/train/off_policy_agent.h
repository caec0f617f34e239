// The trainer's view of a deterministic off-policy agent (DDPG or TD3), so that one training loop
// (agents/train/trainer.h) drives both: acting, one update per env step, the learning state for
// checkpoints, and ∇_a Q1(s, μ(s)) at one state for Mnemo-G's store of environment states.
// Each agent's own update stays in its file (ddpg/ddpg.cc, td3/td3.cc); this is plumbing only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <memory>

#include "agents/buffers/replay_buffer.h"
#include "agents/ddpg/deterministic_actor_critic.h"
#include "agents/train/config.h"
#include "core/rng.h"

namespace mnemo::agents {

// One update's numbers, the same for both algorithms (DDPG has one critic: its qf2_* are NaN and
// the progress CSV leaves them empty).
struct UpdateRecord {
  double qf1_loss = 0.0;
  double qf2_loss = 0.0;
  double qf1_mean = 0.0;
  double qf2_mean = 0.0;
  bool actor_updated = false;
  double actor_loss = 0.0;  // only when actor_updated
};

class OffPolicyAgent {
 public:
  virtual ~OffPolicyAgent() = default;

  virtual void RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) = 0;
  virtual void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
                       Rng& rng,
                       Eigen::Ref<Eigen::VectorXd> action) = 0;
  virtual void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                   Eigen::Ref<Eigen::VectorXd> action) = 0;
  virtual UpdateRecord Update(const ReplayBatch& batch,
                              Rng& rng,
                              ActionGradientTransform* transform) = 0;
  // ∇_a Q1(s, μ(s)) at one observation (Mnemo-G's store_states = environment).
  virtual void ActionGradientAt(const Eigen::Ref<const Eigen::VectorXd>& obs,
                                Eigen::Ref<Eigen::VectorXd> gradient) = 0;
  // Every parameter of every network finite (the divergence check before a checkpoint).
  virtual bool AllFinite() const = 0;
  virtual bool HasSecondCritic() const = 0;

  virtual void Save(std::ostream& out) const = 0;
  virtual void Load(std::istream& in) = 0;

  virtual int batch_size() const = 0;
  virtual std::int64_t buffer_size() const = 0;
  virtual std::int64_t learning_starts() const = 0;
};

// The agent `config.algo` names, for an env with these dimensions and bounds; its networks are
// initialised from `init_rng`.
std::unique_ptr<OffPolicyAgent> MakeOffPolicyAgent(const TrainConfig& config,
                                                   int obs_dim,
                                                   const Eigen::VectorXd& action_low,
                                                   const Eigen::VectorXd& action_high,
                                                   Rng& init_rng);

}  // namespace mnemo::agents
