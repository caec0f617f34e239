// A scripted controller for LunarLander-v2 / LunarLanderContinuous-v2 (envs/box2d/lunar_lander.h),
// written from the task's physics (measured on our Box2D model, default gravity −10):
//   main engine   thrust along the body's up axis (−sin θ, cos θ), 17.5·m_power m/s² on the
//                 4.96 kg lander (m_power ∈ [0.5, 1]; hovering needs ≈ 0.57);
//   side engines  ≈ ±5 rad/s² of angular acceleration and ∓2.5 m/s² sideways (a1 < −0.5, or the
//                 discrete action 1, turns counter-clockwise and pushes towards −x; a1 > 0.5 / 3
//                 the opposite);
//   legs          the leg springs (40 N·m motors) absorb a touchdown below ≈ 1.5 m/s; faster, the
//                 body hits the pad and the episode ends with −100.
// From the observation it recovers x (m from the pad centre), height h above the landing height,
// velocities, angle θ and angular velocity ω, and runs three loops:
//   horizontal  a_x* = −k_x·x − k_v·v_x, tilted thrust gives a_x ≈ −g·θ ⇒ θ* = −a_x*/g, limited
//               (tighter near the ground);
//   attitude    α* = k_θ·(θ* − θ) − k_ω·ω, as a fraction u of the side engines' authority;
//   vertical    a descent-rate profile v_y* = −(v_touch + k_h·h) (capped), thrust fraction
//               p = (g + k_y·(v_y* − v_y) + I)/(17.5·cos θ), g = 10 assumed.
// Both legs down: all engines off, so the lander settles and Box2D puts it to sleep (+100).
// Continuous: a0 = 2p − 1 when p ≥ 0.5 (m_power = p); below the engine's minimum, half-power
// pulses whose average is p (a first-order sigma-delta modulator); a1 = −sign(u)·max(|u|, 0.51)
// when |u| > 0.25. Since its thrust meets p on average, a gravity other than 10 would leave a
// velocity offset; the integral I (only while tracking, |v_y* − v_y| < 1, in the air) removes it.
// Discrete (one engine a step, each at full power): the side engine when the attitude error
// dominates (|u| > 0.5 and |u| ≥ p), else the main engine when p > 0.5, else a small attitude
// correction (|u| > 0.3), else noop. The bang-bang main engine switches at a fixed velocity error
// whatever the gravity, so it needs no integral.
// Measured, seeds 0..499, default options: discrete 500/500 landed at rest, mean return 254.7
// (min 198.3); continuous 500/500, mean 264.7 (min 151.3). Seeds 0..99: gravity −5: 99/100 and
// 99/100 (one hover into the time limit each); gravity −11.5: 100/100 and 100/100. It does not
// model wind: with enable_wind (15, 1.5) only 58/100 and 79/100 land (means 107 and 152).
// (With the legs' former referenceAngle 0: 500/500, mean 251.9 and 499/500, mean 263.1.)
#pragma once

#include <Eigen/Core>

#include "envs/heuristic.h"

namespace mnemo::envs {

class LunarLanderHeuristic : public HeuristicController {
 public:
  explicit LunarLanderHeuristic(bool continuous) : continuous_(continuous) {}

  // Thrust fraction p of the main engine's full power and side command u (fraction of the side
  // engines' authority, + = counter-clockwise) for an observation of LunarLander(Continuous)-v2.
  struct Command {
    double main = 0.0, side = 0.0;
    bool settle = false;  // both legs down: engines off
  };
  // Advances the integrators by one step (1/50 s).
  Command Plan(const Eigen::VectorXd& observation);

  void Reset() override;
  Eigen::VectorXd Act(const Eigen::VectorXd& observation) override;

 private:
  bool continuous_;
  double integral_y_ = 0.0;  // m/s², vertical integral term (continuous)
  double pulse_ = 0.0;       // sigma-delta accumulator (continuous)
};

}  // namespace mnemo::envs
