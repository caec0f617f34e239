#include "envs/box2d/bipedal_walker_heuristic.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "envs/box2d/bipedal_walker.h"
#include "envs/builtin_envs.h"

namespace mnemo::envs {

namespace {

constexpr double kLink = 34.0 / 30.0;  // hip–knee and knee–foot distance (LEG_H)

// The observation of one leg (bipedal_walker.h): hip angle, hip speed/4, knee angle + 1,
// knee speed/6, lower-leg contact, at offset 4 (leg −1) or 9 (leg +1). `hip` here is the thigh's
// angle relative to the hull: the observed hip angle counts from the joint's reference angle
// i·0.05, which is added back (the knee's reference is 0).
struct Leg {
  double hip, hip_speed, knee, knee_speed;
  bool contact;
};

Leg ReadLeg(const Eigen::VectorXd& o, int side) {
  const int b = 4 + 5 * side;
  return {o(b) + bipedal::HipReference(side), 4.0 * o(b + 1), o(b + 2) - 1.0, 6.0 * o(b + 3),
          o(b + 4) > 0.5};
}

struct JointTargets {
  double hip, knee;
};

// Two-link inverse kinematics: the leg angles (from straight down, forward > 0, in the world's
// vertical) that put the foot at (dx, dy) from the hip. The knee bends forward (knee angle < 0):
// the thigh points half the knee bend ahead of the hip–foot line.
JointTargets InverseKinematics(double dx, double dy) {
  const double reach = std::clamp(std::hypot(dx, dy), 0.2, 2.0 * kLink * 0.995);
  const double bend = 2.0 * std::acos(reach / (2.0 * kLink));  // |knee angle|
  const double line = std::atan2(dx, -dy);                     // hip–foot line from vertical
  return {line + 0.5 * bend, -bend};
}

double Pd(double kp, double kd, double target, double q, double q_dot) {
  return kp * (target - q) - kd * q_dot;
}

}  // namespace

void BipedalWalkerHeuristic::Reset() {
  const double start = gait_.stance_fraction - 0.5;  // leg +1's phase is then stance_fraction
  time_ = static_cast<int>(std::lround((start < 0 ? start + 1.0 : start) * gait_.period));
}

Eigen::VectorXd BipedalWalkerHeuristic::Act(const Eigen::VectorXd& o) {
  const BipedalWalkerGait& g = gait_;
  const double hull_angle = o(0), hull_omega = o(1) / 0.04, vx = o(2) / 0.12;
  const double stance_time = g.stance_fraction * g.period / 50.0;  // s
  const double nominal_speed = g.stride / stance_time;
  Eigen::VectorXd a(4);
  for (int side = 0; side < 2; ++side) {
    const Leg leg = ReadLeg(o, side);
    // The phase of this foot in [0, 1): stance first, then swing; the legs half a cycle apart.
    const double phase = std::fmod(time_ / static_cast<double>(g.period) + 0.5 * side, 1.0);
    if (phase < g.stance_fraction) {
      // Stance: the hip servos the hull pitch (only a loaded leg can: in flight nothing corrects
      // it); the knee holds the hip `depth` above the foot, wherever the foot is (its offset from
      // forward kinematics, in the world's vertical).
      const double thigh = hull_angle + leg.hip, shank = thigh + leg.knee;
      const double foot_dx = kLink * (std::sin(thigh) + std::sin(shank));
      const JointTargets target = InverseKinematics(foot_dx, -g.depth);
      a(2 * side) = g.level_kp * (hull_angle - g.pitch_target) + g.level_kd * hull_omega;
      a(2 * side + 1) = Pd(g.knee_kp, g.knee_kd, target.knee, leg.knee, leg.knee_speed);
    } else {
      // Swing: from behind the hip, over an arc, to a landing point ahead of it that moves
      // further ahead when the hull is faster than the nominal speed or pitched nose-down.
      const double s = (phase - g.stance_fraction) / (1.0 - g.stance_fraction);  // 0 → 1
      const double smooth = 0.5 - 0.5 * std::cos(std::numbers::pi * s);
      const double start = g.center - 0.5 * g.stride;
      const double land = g.center + 0.5 * g.stride + g.speed_gain * (vx - nominal_speed) -
                          g.pitch_gain * hull_angle;
      const double dx = start + (land - start) * smooth;
      const double dy = -g.depth + g.lift * std::sin(std::numbers::pi * s);
      const JointTargets target = InverseKinematics(dx, dy);
      // Joint angles are relative to the hull: the world-vertical hip target minus the pitch.
      a(2 * side) = Pd(g.hip_kp, g.hip_kd, target.hip - hull_angle, leg.hip, leg.hip_speed);
      a(2 * side + 1) = Pd(g.knee_kp, g.knee_kd, target.knee, leg.knee, leg.knee_speed);
    }
  }
  ++time_;
  return a.cwiseMax(-1.0).cwiseMin(1.0);
}

void RegisterBipedalWalkerHeuristics() {
  RegisterHeuristic("BipedalWalker-v3", [] { return std::make_unique<BipedalWalkerHeuristic>(); });
}

}  // namespace mnemo::envs
