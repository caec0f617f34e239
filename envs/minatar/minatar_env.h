// MinAtar/<Name>-v0 and -v1: a MinAtar game behind the Env interface, as the reference's
// `Environment` wrapper plus its Gymnasium registration (specs/minatar.md §1.2, §1.5).
//   observation Box(0, 1, (100·C,), float32): the game's 10×10×C grid as 0.0/1.0, index
//               (10·y + x)·C + c (envs/minatar/game.h); the channel names are channel_names().
//   action      v0: Discrete(6), the full set n l u r d f; v1: Discrete(|minimal set|), mapped
//               through the game's minimal action set before the sticky draw (so stickiness works
//               on full-set actions, as the reference's gym wrapper does).
//   Step        (1) one uniform u from the stream; (2) u < sticky_action_prob → the executed action
//               is last_action; (3) last_action = the executed action; (4) the game's step. The
//               draw happens on every step, with p = 0 and when already terminal too (§9.8).
//   Reset(seed) a seed s ∈ [0, 2^32 − 1] reseeds the ONE stream shared by the wrapper and the game
//               (the reference's seed(s)), then the game resets; no seed continues the stream (the
//               very first reset of an unseeded env uses seed 0). last_action (0 at construction)
//               survives resets, as in the reference.
//   terminated  the game's terminal flag. No step limit by default (§1.4): the registry's option
//               max_episode_steps adds a TimeLimit. reward: the game's integer reward. info: none.
// Options: sticky_action_prob (0.1, in [0, 1]); difficulty_ramping (true; Breakout and Freeway
// ignore it).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/minatar/game.h"
#include "envs/minatar/numpy_random.h"
#include "envs/options.h"

namespace mnemo::envs {

struct MinAtarOptions {
  int version = 0;                  // 0: all six actions; 1: the minimal action set
  double sticky_action_prob = 0.1;  // probability of repeating the last executed action
  bool difficulty_ramping = true;   // passed to the game as `ramping`

  void Read(OptionReader& reader);
  void Validate(const std::string& env_id) const;  // throws InvalidArgument naming the field
};

class MinAtarEnv : public Env {
 public:
  MinAtarEnv(std::unique_ptr<minatar::Game> game, const MinAtarOptions& options);

  std::string id() const override { return id_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return 1.0; }  // one frame; there is no simulated time

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  Eigen::VectorXd Observation() const;
  const std::vector<std::string>& channel_names() const { return game_->channel_names(); }
  int num_channels() const { return game_->num_channels(); }
  int last_action() const { return last_action_; }
  bool game_over() const { return game_->terminal(); }
  std::optional<int> difficulty_ramp() const { return game_->difficulty_ramp(); }
  const MinAtarOptions& options() const { return options_; }
  minatar::Game& game() { return *game_; }
  const minatar::Game& game() const { return *game_; }
  minatar::NumpyRandomState& rng() { return rng_; }

 private:
  std::unique_ptr<minatar::Game> game_;
  MinAtarOptions options_;
  std::string id_;
  Space observation_space_, action_space_;
  minatar::NumpyRandomState rng_;
  bool seeded_ = false;
  int last_action_ = 0;
};

// Registers MinAtar/<id_name>-v0 and -v1 (family "minatar", no time limit) for a game made by
// `make(ramping)`.
void RegisterMinAtarGame(const std::string& id_name,
                         const std::function<std::unique_ptr<minatar::Game>(bool)>& make);

}  // namespace mnemo::envs
