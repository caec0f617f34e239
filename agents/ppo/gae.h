// Generalised advantage estimation, GAE(γ, λ) (Schulman et al. 2016, "High-Dimensional Continuous
// Control Using Generalized Advantage Estimation", eq. 16), over a rollout of T steps × N envs,
// with terminated and truncated kept apart (ARCHITECTURE.md: truncation bootstraps).
//
// Step t of env e (flat index t·N + e, CleanRL's reshape order) saw s_t, took a_t, got r_t and the
// flags d_t (terminated) and u_t (truncated) that env.step returned for THAT step. After d_t or
// u_t the vector env resets, so s_{t+1} belongs to the next episode. The value of what follows
// step t is
//   V⁺_t = 0                  if d_t                 (a terminal state has value 0)
//        = V(s_final,t)       else if u_t            (the truncated episode's final observation:
//                                                    `final_values`, computed by the caller)
//        = V(s_{t+1})         else if t < T − 1      (`values` at t + 1)
//        = V(s_T)             else                   (`last_values`, the obs after the rollout)
// and, with c_t = 0 if d_t or u_t (the episode ended: no credit flows back across a reset) else 1,
//   δ_t = r_t + γ V⁺_t − V(s_t)
//   A_t = δ_t + γ λ c_t A_{t+1},   A_T = 0
//   R_t = A_t + V(s_t)                                            (CleanRL's `returns`)
// A step that is both terminated and truncated counts as terminated. CleanRL treats a truncation
// as a termination (its issue #198); this is the bootstrapped form the issue asks for.
// Arithmetic in float32, CleanRL's order: δ = r + γ·V⁺ − V, A = δ + γ·λ·c·A'.
#pragma once

#include <Eigen/Core>

namespace mnemo::agents {

// Every row vector is 1 × (T·N) except last_values (1 × N). terminated / truncated hold 0 or 1;
// final_values is read only where u_t = 1 and d_t = 0. MNEMO_CHECK on shapes; γ, λ ∈ [0, 1] are
// the caller's to validate (PPOOptions::Validate).
void ComputeGae(int num_steps,
                int num_envs,
                double gamma,
                double lambda,
                const Eigen::Ref<const Eigen::MatrixXf>& rewards,
                const Eigen::Ref<const Eigen::MatrixXf>& values,
                const Eigen::Ref<const Eigen::MatrixXf>& terminated,
                const Eigen::Ref<const Eigen::MatrixXf>& truncated,
                const Eigen::Ref<const Eigen::MatrixXf>& final_values,
                const Eigen::Ref<const Eigen::MatrixXf>& last_values,
                Eigen::Ref<Eigen::MatrixXf> advantages,
                Eigen::Ref<Eigen::MatrixXf> returns);

}  // namespace mnemo::agents
