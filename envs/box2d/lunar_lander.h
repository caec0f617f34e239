// LunarLander-v2 and LunarLanderContinuous-v2 (specs/gymnasium-envs.md §15, Box2D notes §17.2),
// on Box2D 2.4.1. One class; the option `continuous` picks the action space:
//   LunarLander-v2            Discrete(4): 0 noop, 1 left orientation engine, 2 main, 3 right
//   LunarLanderContinuous-v2  Box(−1, 1, (2,), float32), clipped to [−1, 1]: a0 > 0 fires the main
//                             engine at m_power = (a0 + 1)/2; |a1| > 0.5 fires the side engine of
//                             sign(a1) at s_power = clip(|a1|, 0.5, 1).
// World: gravity (0, gravity), sleeping allowed, Step(1/50, 180, 60); 1 m = 30 px (SCALE).
//   moon: static edges (0,0)–(20,0) and 10 two-sided edges through the smoothed terrain
//         (12 heights U(0, H/2), h[3..7] = helipad_y = H/4, smooth_y[i] = 0.33·(h[i−1]+h[i]+h[i+1])
//         with h[−1] = h[11]); pad between x = 8 and x = 12 at y = 3.3.
//   lander: polygon LANDER_POLY/30, density 5, friction 0.1, category 0x10, mask 0x01, at
//         (10, 40/3), pushed at reset by the force (U(±1000), U(±1000)) for the first step.
//   legs: boxes of half-extents (2/30, 8/30), density 1, category 0x20, mask 0x01, at
//         (10 ∓ 2/3, 40/3), angle i·0.05, revolute joints with the non-coincident local anchors
//         (0,0) / (i·2/3, 0.6), motor 0.3·i rad/s capped at 40 N·m, limits [0.4, 0.9] (i = −1,
//         legs[0]) and [−0.9, −0.4] (i = +1, legs[1]) counted from referenceAngle = i·0.05 (leg
//         angle − lander angle at creation, pybox2d's default): the leg's angle relative to the
//         lander stays in [0.35, 0.85] (legs[0]) and [−0.85, −0.35] (legs[1]).
//   wind (enable_wind, neither leg touching): force tanh(sin(0.02k) + sin(0.01πk))·wind_power
//         along +x and torque tanh(sin(0.02j) + sin(0.01πj))·turbulence_power, k, j += 1 a step.
//   engines: impulses with the dispersion d0, d1 ~ U(−1, 1)/30 drawn every step (§15.3).
// observation (8, float32) =
//   [(x − 10)/10, (y − (helipad_y + 0.6))/(H/2), 0.2·vx, (H/2)/50·vy, angle, 0.4·ω,
//    legs[0] contact, legs[1] contact]   (x, y: body origin; vx, vy: centre-of-mass velocity)
//   Declared bounds (Gymnasium ≤ 0.29, v2): ±1.5, ±1.5, ±5, ±5, ±π, ±5, [0, 1], [0, 1]; they are
//   not enforced (a strong upward initial push can carry s1 above 1.5, as in Gymnasium).
// reward = (shaping − prev_shaping) − 0.3·m_power − 0.03·s_power (no shaping term on the first
//   step of an episode), shaping = −100·‖(s0,s1)‖ − 100·‖(s2,s3)‖ − 100·|s4| + 10·s6 + 10·s7,
//   computed in double from the float32 body state before the float32 cast of the observation.
// terminated: the lander body touched the moon (game over) or |s0| ≥ 1 ⇒ reward = −100; then the
//   lander body is asleep (Box2D: the island below 0.01 m/s and 2°/s for 0.5 s) ⇒ reward = +100
//   (checked second, so it wins). Both replace the step's reward.
// Reset: a fresh b2World, terrain, lander, legs, then the observation of one noop step (its reward
//   is dropped but sets prev_shaping; it draws dispersion and, with wind, advances k and j).
// info: reward_shaping + reward_main_fuel + reward_side_fuel + reward_terminal = reward. On a
//   terminating step the first three are 0 (the ±100 replaces them) and reward_terminal = ±100;
//   otherwise reward_terminal = 0. Diagnostics: shaping (the potential), main_power, side_power
//   (0 when an engine does not fire), game_over, awake (0/1), wind_force, wind_torque.
//
// Deliberate differences from Gymnasium 0.29.1 (LunarLander-v2):
//   1. A new b2World is made at every reset and the wind phases k, j are drawn at every reset
//      from the env's own generator (randint in [−9999, 9999)), as Gymnasium 1.x (v3) does; v2
//      reused one world (non-deterministic, Gymnasium issue #728) and drew the phases once from
//      numpy's global generator. Physics, observation and reward are otherwise those of v2.
//   2. wind_power outside [0, 20] and turbulence_power outside [0, 2] are rejected
//      (InvalidArgument); Gymnasium only warns there. gravity outside (−12, 0) is rejected as
//      Gymnasium asserts. Non-finite values are rejected too.
//   3. Random numbers come from Rng (mt19937_64), not numpy's PCG64: same distributions, other
//      draws (spec §0).
//   4. Box2D 2.4.1 instead of pybox2d's Box2D 2.3.0: edges are two-sided (SetTwoSided), revolute
//      joint limits are solved as separate constraints (§17.2.2) ⇒ small numerical differences.
//   5. Rendering particles are not simulated (they never touch the lander, §15.3.5).
//   6. A Step before any Reset acts on the state that Reset(0) gives (the constructor builds it);
//      Gymnasium asserts instead.
//   7. info carries the reward terms and diagnostics above; Gymnasium's info is empty.
#pragma once

#include <box2d/box2d.h>

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "core/rng.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

struct LunarLanderOptions {
  bool continuous = false;        // Box(−1, 1, (2,)) instead of Discrete(4)
  double gravity = -10.0;         // m/s², must be in (−12, 0)
  bool enable_wind = false;       // wind and turbulence while no leg touches the ground
  double wind_power = 15.0;       // peak wind force (N), in [0, 20]
  double turbulence_power = 1.5;  // peak turbulence torque (N·m), in [0, 2]

  void Read(OptionReader& reader);
  // Throws InvalidArgument naming the option and the value (`id` prefixes the field).
  void Validate(const std::string& id) const;
};

// Constants of §15.1 in metres (pixels / SCALE) where Box2D sees them.
struct LunarLanderConstants {
  static constexpr double kFps = 50.0;
  static constexpr double kScale = 30.0;
  static constexpr double kMainEnginePower = 13.0;
  static constexpr double kSideEnginePower = 0.6;
  static constexpr double kInitialRandom = 1000.0;
  static constexpr double kLegAway = 20.0 / kScale, kLegDown = 18.0 / kScale;
  static constexpr double kLegW = 2.0 / kScale, kLegH = 8.0 / kScale;
  static constexpr double kLegSpringTorque = 40.0;
  static constexpr double kSideEngineHeight = 14.0 / kScale, kSideEngineAway = 12.0 / kScale;
  static constexpr double kMainEngineY = 4.0 / kScale;
  static constexpr double kW = 600.0 / kScale, kH = 400.0 / kScale;  // 20 × 13.333 m
  static constexpr int kChunks = 11;
  static constexpr double kHelipadY = kH / 4.0;
};

class LunarLander : public Env {
 public:
  explicit LunarLander(const LunarLanderOptions& options = {}, std::string id = "LunarLander-v2");
  ~LunarLander() override;
  LunarLander(const LunarLander&) = delete;
  LunarLander& operator=(const LunarLander&) = delete;

  std::string id() const override { return id_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return 1.0 / LunarLanderConstants::kFps; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  const LunarLanderOptions& options() const { return options_; }

  // The 8 state entries in double (before the float32 cast of the observation), from the bodies.
  std::array<double, 8> State() const;
  bool game_over() const { return game_over_; }
  bool leg_contact(int i) const { return leg_contact_[i]; }
  // Terrain of this episode: chunk_x[i] = 2i and the smoothed heights, i = 0..10.
  const std::array<double, LunarLanderConstants::kChunks>& smooth_y() const { return smooth_y_; }
  int wind_idx() const { return wind_idx_; }
  int torque_idx() const { return torque_idx_; }

  // Box2D access for tests and diagnostics (valid until the next Reset).
  b2World* world() { return world_.get(); }
  b2Body* lander() { return lander_; }
  b2Body* leg(int i) { return legs_[i]; }
  // Moves the lander and its legs rigidly so that the lander's origin is at (x, y) with the given
  // angle, gives the assembly the rigid velocity (vx, vy, omega) about the lander's origin, and
  // wakes it. Contact flags are left to the contact listener.
  void PlaceLander(double x, double y, double angle, double vx, double vy, double omega);

 private:
  class ContactListener;

  void BuildWorld();
  StepResult Simulate(const Eigen::VectorXd& action);

  LunarLanderOptions options_;
  std::string id_;
  Space observation_space_, action_space_;
  Rng rng_;
  bool first_reset_pending_ = false;  // the constructor's Reset(0) does not count

  std::unique_ptr<ContactListener> listener_;
  std::unique_ptr<b2World> world_;  // destroyed before the listener
  b2Body* moon_ = nullptr;
  b2Body* lander_ = nullptr;
  std::array<b2Body*, 2> legs_{nullptr, nullptr};
  std::array<bool, 2> leg_contact_{false, false};
  bool game_over_ = false;
  std::optional<double> prev_shaping_;
  std::array<double, LunarLanderConstants::kChunks> smooth_y_{};
  int wind_idx_ = 0, torque_idx_ = 0;
};

}  // namespace mnemo::envs
