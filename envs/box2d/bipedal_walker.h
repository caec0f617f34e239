// BipedalWalker-v3 and BipedalWalkerHardcore-v3 on Box2D 2.4.1 (specs/gymnasium-envs.md §14,
// Box2D 2.3 → 2.4 notes §17.2).
//   world     gravity (0, −10), step 1/50 s with 180 velocity / 60 position iterations, sleeping
//             allowed; a hull (density 5) and two legs of an upper (density 1) and a lower part
//             (density 1), created at angle i·0.05 for leg i = −1, +1 and joined by four
//             motorised revolute joints with the spec's non-coincident local anchors and
//             referenceAngle = angle_B − angle_A at creation (pybox2d's default, §14.2): i·0.05 at
//             the hips, 0 at the knees; walker fixtures category 0x20 / mask 0x01, so they
//             touch only the terrain (category 0x01): 199 two-sided edges (friction 2.5) and, with
//             hardcore, stumps, stairs and pit walls (static quads, friction 2.5).
//   action (4) = hip(−1), knee(−1), hip(+1), knee(+1) in [−1, 1]: joint j gets motorSpeed
//             SPEED_j·sign(a_j) (4 rad/s hips, 6 rad/s knees) and maxMotorTorque 80·clip(|a_j|, 0,
//             1).
//   observation (24, float32) = hull angle, 0.04·ω, 0.12·vx, 0.08·vy, then per leg (−1, +1): hip
//             angle, hip speed/4, knee angle + 1, knee speed/6, lower-leg ground contact (0/1);
//             joint angles are Box2D's, angle_B − angle_A − referenceAngle, so the hip angle of
//             leg i is (upper-leg angle − hull angle) − i·0.05, and the hip limits [−0.8, 1.1]
//             allow the upper leg [−0.8 + i·0.05, 1.1 + i·0.05] relative to the hull;
//             then 10 lidar fractions in [0, 1] (rays from the hull origin, 160/30 m long, at
//             angles 1.5·k/10 from straight down towards +x; closest terrain hit, 1 = no hit).
//   reward  = Δshaping − Σ_j 0.00035·80·clip(|a_j|, 0, 1), shaping = 130·x_hull/30 − 5·|hull
//             angle|; replaced by −100 when the hull touches the terrain or x_hull < 0.
//   terminated: that fall, or x_hull > (200 − 10)·14/30 (the far end; no bonus).
//   reset:    new terrain from the env's generator (grass random walk; with hardcore random
//             stumps, stairs and pits), a horizontal push U(−5, 5) N on the hull, then one physics
//             step with action 0 whose observation is returned (its reward only sets the shaping
//             baseline).
// info: reward_forward (130·Δx/30) + reward_angle (−5·Δ|angle|) + reward_torque + reward_fall
//       (−100 on a fall, the other three are then 0) = reward; x_position, x_velocity (hull),
//       hull_contact (1 on the step the hull touched the terrain).
//
// Deliberate differences from Gymnasium (pybox2d on Box2D 2.3.0):
//  - Box2D 2.4.1 solves revolute limits as two one-sided constraints: same model, trajectories
//    differ in float rounding after a few steps (§17.2.2). Terrain edges are two-sided
//    (SetTwoSided), as 2.3's edges were.
//  - Sleeping: 2.3's motor setters call SetAwake(true) every step, which in 2.3 only wakes a
//    sleeping body (it does not reset the sleep timer of an awake one), so a walker at rest for
//    0.5 s still falls asleep at the end of a step (velocities zeroed) and is woken by the next
//    step's setters. 2.4.1's setters wake only when the value changes, and 2.4.1's SetAwake(true)
//    always resets the timer; so each step this env wakes exactly the walker bodies that are
//    asleep, as 2.3 did. Left over: a setter whose value changed resets the timer in 2.4.1.
//  - Random numbers come from Rng (mt19937_64), not numpy's PCG64 (§0 "RNG"): same
//    distributions, other terrains for the same seed number. Clouds (rendering only) are not drawn.
//  - A new b2World per reset (Gymnasium reuses one and destroys the bodies), so a seed gives the
//    same trajectory whatever ran before. No rendering. Step before the first Reset throws.
#pragma once

#include <box2d/box2d.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

namespace bipedal {
inline constexpr double kFps = 50.0;
inline constexpr double kScale = 30.0;
inline constexpr double kMotorsTorque = 80.0;
inline constexpr double kSpeedHip = 4.0;
inline constexpr double kSpeedKnee = 6.0;
inline constexpr double kLidarRange = 160.0 / kScale;
inline constexpr double kInitialRandom = 5.0;
inline constexpr double kLegDown = -8.0 / kScale;
inline constexpr double kLegW = 8.0 / kScale;
inline constexpr double kLegH = 34.0 / kScale;
inline constexpr double kViewportW = 600.0;
inline constexpr double kViewportH = 400.0;
inline constexpr double kTerrainStep = 14.0 / kScale;
inline constexpr int kTerrainLength = 200;
inline constexpr double kTerrainHeight = 400.0 / kScale / 4.0;
inline constexpr int kTerrainGrass = 10;
inline constexpr int kTerrainStartpad = 20;
inline constexpr double kFriction = 2.5;
// Leg i (−1, +1) is created at angle i·kLegInitialAngle, so its hip's referenceAngle is
// i·kLegInitialAngle: HipReference(side) for side 0 (leg −1) and 1 (leg +1).
inline constexpr double kLegInitialAngle = 0.05;
inline constexpr double HipReference(int side) {
  return (side == 0 ? -1.0 : 1.0) * kLegInitialAngle;
}
// The far end: x_hull beyond it ends the episode.
inline constexpr double kTerrainEnd = (kTerrainLength - kTerrainGrass) * kTerrainStep;
}  // namespace bipedal

struct BipedalWalkerOptions {
  bool hardcore = false;  // stumps, stairs and pits

  void Read(OptionReader& reader);
};

class BipedalWalker : public Env {
 public:
  // A hardcore obstacle: its kind, the terrain point it starts at and its static quads (a stump:
  // 1, a staircase: 3 or 4 steps, a pit: its 2 walls).
  struct Obstacle {
    enum class Kind { kStump, kStairs, kPit } kind;
    int start;
    int polygons;
  };

  BipedalWalker(const BipedalWalkerOptions& options, std::string id);
  explicit BipedalWalker(const BipedalWalkerOptions& options = {});
  ~BipedalWalker() override;
  BipedalWalker(const BipedalWalker&) = delete;
  BipedalWalker& operator=(const BipedalWalker&) = delete;

  std::string id() const override { return id_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return 1.0 / bipedal::kFps; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  const BipedalWalkerOptions& options() const { return options_; }
  // The walker and its world (after the first Reset), for tests and diagnostics.
  b2World* world() { return world_.get(); }
  b2Body* hull() { return hull_; }
  // upper(−1), lower(−1), upper(+1), lower(+1)
  const std::array<b2Body*, 4>& legs() const { return legs_; }
  // hip(−1), knee(−1), hip(+1), knee(+1)
  const std::array<b2RevoluteJoint*, 4>& joints() const { return joints_; }
  bool ground_contact(int side) const { return ground_contact_[side]; }  // 0: leg −1, 1: leg +1
  bool game_over() const { return game_over_; }
  // The terrain profile: x_i = i·TERRAIN_STEP, y_i, i = 0..199; and the obstacles of hardcore
  // terrain.
  const std::vector<double>& terrain_x() const { return terrain_x_; }
  const std::vector<double>& terrain_y() const { return terrain_y_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  // The 10 lidar fractions of the last observation.
  const std::array<double, 10>& lidar() const { return lidar_; }

 private:
  class ContactListener : public b2ContactListener {
   public:
    explicit ContactListener(BipedalWalker& env) : env_(env) {}
    void BeginContact(b2Contact* contact) override;
    void EndContact(b2Contact* contact) override;

   private:
    BipedalWalker& env_;
  };

  void GenerateTerrain();
  void CreateWalker();
  void AddTerrainPolygon(const std::array<b2Vec2, 4>& vertices);
  // Sets the motors, steps the world, casts the lidar; returns the (float32) observation.
  Eigen::VectorXd Simulate(const Eigen::VectorXd& action);

  BipedalWalkerOptions options_;
  std::string id_;
  Space observation_space_, action_space_;
  Rng rng_{0};
  ContactListener listener_{*this};
  std::unique_ptr<b2World> world_;
  b2Body* hull_ = nullptr;
  std::array<b2Body*, 4> legs_{};
  std::array<b2RevoluteJoint*, 4> joints_{};
  std::array<bool, 2> ground_contact_{};
  bool game_over_ = false;
  double prev_forward_ = 0.0, prev_angle_ = 0.0;  // 130·x/30 and 5·|angle| after the last step
  std::vector<double> terrain_x_, terrain_y_;
  std::vector<Obstacle> obstacles_;
  std::array<double, 10> lidar_{};
};

}  // namespace mnemo::envs
