// The per-state operators of Mnemo-G after retrieval, batched over a minibatch (one state per
// column, d_a × B float matrices, as agents/nn's action-gradients):
//   AdaptiveGateBatch          β_b of eq. 10 (reference/adaptive_gate.h)
//   FuseGradientBatch          ∇_b^all of eq. 9 (kRecursive) or App. B / App. E eq. 45 (kConvex),
//                              with the gate or a fixed β (reference/gradient_fusion.h)
//   PerturbActionBatch         a_pert of eq. 11 and its λ_t (reference/perturbed_action.h)
//   ActorActionDirectionBatch  h(s) of the three actor-update forms, eq. 12 / eq. 46 / Alg. 2
//                              line 16 (reference/actor_update.h): the actor's parameter direction
//                              is mean_b J_π(s_b) h(s_b), i.e. the actor's backward pass fed with
//                              h / B (ascent) or −h / B (the gradient of a loss to minimise)
//   AcrossBatchVariance        (1/B) Σ_b ‖x_b − x̄‖², the across-minibatch variance of Lemma B.1
// Options are the reference's structs (GradientFusionOptions, PerturbationSchedule), which document
// the defaults. Each column is computed in double with the reference's formulas and stored as
// float. No allocation. Inputs are checked: sizes and finiteness (InvalidArgument naming the
// argument).
#pragma once

#include <Eigen/Core>

#include "reference/actor_update.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"

namespace mnemo::batched {

// beta(b) = clip(σ(α c_b), ε, 1 − ε), c_b = ⟨∇^hist_b, ∇_b⟩ / (‖∇^hist_b‖ ‖∇_b‖ + ε) (eq. 10);
// β = 1/2 for a zero ∇^hist_b (empty memory). α finite, 0 < ε < 1/2 (fields "alpha", "eps").
void AdaptiveGateBatch(const Eigen::Ref<const Eigen::MatrixXf>& grad_hist,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad,
                       double alpha,
                       double eps,
                       Eigen::Ref<Eigen::VectorXf> beta);

// fused.col(b) = β_b ∇^all_prev + (1 − β_b) ∇_b (kRecursive, eq. 9) or (1 − β_b) ∇_b + β_b ∇^hist_b
// (kConvex, App. B / E), β_b from eq. 10 or options.beta. grad_all_prev (kRecursive only) is
// d_a × B (one previous fused direction per column) or d_a × 1 (one shared ∇_{t−1}^all, the
// literal eq. 9 with a single running direction); pass zeros at t = 1. Which of the two the agent
// keeps is its choice: eq. 9 is written for one state per update. fused may not alias the inputs.
void FuseGradientBatch(const Eigen::Ref<const Eigen::MatrixXf>& grad,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad_hist,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad_all_prev,
                       const GradientFusionOptions& options,
                       Eigen::Ref<Eigen::MatrixXf> fused,
                       Eigen::Ref<Eigen::VectorXf> beta);

// perturbed.col(b) = actions.col(b) + λ_t direction.col(b) / (‖direction.col(b)‖ + ε) (eq. 11);
// returns λ_t = schedule.Lambda(t). perturbed may alias actions.
double PerturbActionBatch(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                          const Eigen::Ref<const Eigen::MatrixXf>& direction,
                          double t,
                          const PerturbationSchedule& schedule,
                          Eigen::Ref<Eigen::MatrixXf> perturbed);

// h.col(b) by form: kPerturbedCritic ∇_a Q(s_b, a_pert,b) (the caller's critic, evaluated at
// `perturbed`, passed as critic_grad); kChainRule ∇^all_b (`fused`); kTargetRegression
// a_pert,b − π(s_b) (`perturbed` − `actions`). Only the inputs the form reads are checked; the
// others may be empty.
void ActorActionDirectionBatch(ActorUpdateForm form,
                               const Eigen::Ref<const Eigen::MatrixXf>& actions,
                               const Eigen::Ref<const Eigen::MatrixXf>& fused,
                               const Eigen::Ref<const Eigen::MatrixXf>& perturbed,
                               const Eigen::Ref<const Eigen::MatrixXf>& critic_grad,
                               Eigen::Ref<Eigen::MatrixXf> h);

// (1/B) Σ_b ‖x_b − x̄‖² over the columns x_b of x (B ≥ 1), in double: the trace of the
// across-minibatch covariance (population form), Lemma B.1's Var for a vector.
double AcrossBatchVariance(const Eigen::Ref<const Eigen::MatrixXf>& x);

}  // namespace mnemo::batched
