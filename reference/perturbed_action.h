// The perturbed action of Mnemo-G (eq. 11) and its magnitude schedule:
//
//   λ_t = λ_min + (t / T_max)(λ_max − λ_min),
//   a_pert = π_θt(s_t) + λ_t ∇_t^all / (‖∇_t^all‖ + ε).
//
// Preconditions: 0 ≤ t ≤ T_max, T_max > 0, 0 ≤ λ_min ≤ λ_max (the paper: "positive thresholds"),
// ε > 0. With ∇^all = 0 the action is unchanged. The schedule is evaluated as std::lerp, so
// λ_0 = λ_min and λ_{T_max} = λ_max exactly. Errors name lambda_min, lambda_max (also when it is
// below lambda_min), t_max, eps, t, action, direction. (This λ_t is the step magnitude; App. E's
// λ_t is a fusion weight — notation.md: lambda_step vs lambda_mix.)
#pragma once

#include <Eigen/Core>

namespace mnemo {

// Provenance of the defaults: none is from the paper, which says only that λ_max and λ_min are
// "some positive threshold" and that T_max is "the maximum iteration number" (text after eq. 11).
struct PerturbationSchedule {
  /// λ_min ≥ 0. Default 0: ours (the schedule starts at the unperturbed action; the paper asks
  /// for a positive λ_min but gives no value, and 0 is allowed here as its limit).
  double lambda_min = 0.0;
  /// λ_max ≥ λ_min. Default 0.1: ours (a step small against actions in [−1, 1], the usual
  /// normalised action range); the paper gives no value.
  double lambda_max = 0.1;
  /// T_max > 0, the last iteration. Default 1: ours (t is then the fraction of training done); the
  /// paper's T_max is the run's iteration count, known only to the caller.
  double t_max = 1.0;
  /// ε > 0 of eq. 11. Default 1e-8: ours (a stabiliser); the paper gives no value.
  double eps = 1e-8;

  void Validate() const;          // throws InvalidArgument naming the field
  double Lambda(double t) const;  ///< λ_t; throws unless 0 ≤ t ≤ T_max
};

struct PerturbedAction {
  double lambda = 0.0;     ///< λ_t
  Eigen::VectorXd action;  ///< a_pert
};

PerturbedAction PerturbAction(const Eigen::VectorXd& action,
                              const Eigen::VectorXd& direction,
                              double t,
                              const PerturbationSchedule& schedule);

}  // namespace mnemo
