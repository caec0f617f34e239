// A scripted gait for BipedalWalker-v3 (envs/box2d/bipedal_walker.h), from the observation only.
// A clock (period `period` env steps) runs both legs half a cycle apart; each leg spends the first
// `stance_fraction` of its cycle in stance and the rest swinging (a fraction < 0.5, as tuned, gives
// a running gait with short flight phases).
//   stance: the hip servos the hull pitch to pitch_target, a = level_kp·(angle − pitch_target) +
//           level_kd·ω (a positive hip torque on a loaded leg pitches the hull down); the knee
//           holds the hip `depth` above the foot wherever the foot is (foot offset by forward
//           kinematics).
//   swing:  the foot follows a path relative to the hip, from behind (center − stride/2) on a
//           half-sine arc `lift` high to a landing point ahead (center + stride/2) that moves
//           further ahead when the hull is faster than the gait's nominal speed
//           (stride / stance time) or pitched nose-down, which brakes and catches it; the path
//           point becomes hip and knee targets by two-link inverse kinematics (both links 34/30 m,
//           knee bent forward) in the world's vertical, tracked by PD.
// Every action is clipped to [−1, 1]; a PD output a is a torque of 80·a through the env's capped
// velocity motors.
#pragma once

#include <Eigen/Core>

#include "envs/heuristic.h"

namespace mnemo::envs {

// Why these numbers. The gait above with its first parameters (a random search over 20 training
// terrains) fell on 23 of seeds 0–199 and 100 of seeds 2000–2999. Every fall looked the same: the
// hull drifts nose-down over 40–60 steps (pitch −0.1 → −0.3 rad) at ~4.5 m/s, the stance hips reach
// their +1.1 rad limit (legs far ahead of a pitched hull) so the pitch servo loses its grip, and
// the hull rotates into the ground within ~30 steps. The pitch can only be corrected while a foot
// is on the ground, and that gait spent about half of every cycle in flight. So the parameters were
// re-tuned for robustness first: a (1+1) evolution strategy on 80 training terrains (seeds
// 1000–1079), each run twice, as is and with N(0, 0.08²) noise on every action (a walker that
// survives kicks has margin on terrain it has not seen), scoring mean return − 300·fall rate −
// 150·time-out rate − 0.03·mean steps. The result stands longer on each foot (29 % of the cycle),
// holds the hull slightly nose-down (a lean it keeps without drifting) with a stiffer pitch servo,
// and runs a little slower (~3.7 m/s).
// The gait was tuned when the env's hip joints had referenceAngle 0; since they follow pybox2d's
// i·0.05 (bipedal_walker.h), it adds i·0.05 back to each observed hip angle to get the thigh's
// angle relative to the hull, which is what its kinematics use: the same physical state gives the
// same action as before. What changed physically is the hip range, now [−0.8, 1.1] + i·0.05 (0.05
// less reach ahead for leg −1, 0.05 more for leg +1). Without that correction seeds 0–199 give 2
// falls.
// Measured (normal terrain, Make("BipedalWalker-v3"), Reset(seed), `mnemo env rollout`):
//   seeds 0–199:     200 reach the far end, 0 falls, 0 time-outs; return mean 336.5, min 335.75;
//                    1152.6 steps on average, at most 1164 of the 1600 allowed (seed 0: 1146
//                    steps, return 337.2).
//   seeds 2000–2999: 1000 reach the far end, 0 falls; return mean 336.6, min 335.45; at most 1171
//                    steps.
//   with N(0, 0.1²) noise on every action (Rng(1000 + seed).Normal(), then clipped to [−1, 1]),
//   seeds 0–199: 33 falls (31 with the former referenceAngle 0; the old parameters: all 200 fall).
// The digits below are exactly the ones measured: a walk is chaotic, rounded values would give
// other trajectories. (Hardcore terrain is beyond this gait: it has no look-ahead for stumps,
// stairs or pits.)
struct BipedalWalkerGait {
  int period = 46;                   // env steps per gait cycle
  double stance_fraction = 0.29244;  // of the cycle each foot is in stance (< 0.5: flight phases)
  double stride = 0.95542;           // m from a swing's start (behind the hip) to its landing point
  double center = -0.056461;         // m ahead of the hip of the middle of the swing path
  double depth = 2.1271;             // m of the stance foot below the hip
  double lift = 0.62438;             // m the swinging foot rises at mid-swing
  double hip_kp = 3.062, hip_kd = 0.062244;     // swing hip PD (per rad, per rad/s)
  double knee_kp = 1.251, knee_kd = 0.056496;   // knee PD
  double level_kp = 1.487, level_kd = 0.13794;  // hull pitch servo through the stance hips
  double pitch_target = -0.071517;  // rad: the pitch the stance hips hold (< 0: nose-down lean)
  double speed_gain = 0.31356;      // s: landing point shift per m/s above the nominal speed
  double pitch_gain = 0.088599;     // m: landing point shift ahead per rad of nose-down hull pitch
};

class BipedalWalkerHeuristic : public HeuristicController {
 public:
  explicit BipedalWalkerHeuristic(const BipedalWalkerGait& gait = {}) : gait_(gait) {}
  // Restarts the clock with leg +1 just lifting off (leg −1 half a cycle away).
  void Reset() override;
  Eigen::VectorXd Act(const Eigen::VectorXd& observation) override;

  const BipedalWalkerGait& gait() const { return gait_; }
  // The gait clock in env steps since Reset.
  int time() const { return time_; }

 private:
  BipedalWalkerGait gait_;
  int time_ = 0;
};

}  // namespace mnemo::envs
