// Whole-parameter-vector operations of the training loops.
//
// Global gradient-norm clipping, as torch.nn.utils.clip_grad_norm_(parameters, max_norm) with the
// 2-norm: ‖g‖ = √(Σ over every parameter of every network g²); c = max_norm / (‖g‖ + 1e-6);
// g ← c·g when c < 1 (torch multiplies by min(c, 1)). Returns ‖g‖ before clipping. The sum of
// squares is accumulated in double.
//
// Polyak averaging (DDPG/TD3 target networks): θ' ← τ θ + (1 − τ) θ', τ ∈ [0, 1] (CleanRL:
// `target.copy_(tau * param + (1 - tau) * target)`).
#pragma once

#include <Eigen/Core>
#include <initializer_list>

#include "agents/nn/mlp.h"

namespace mnemo::nn {

// max_norm > 0 finite (InvalidArgument "clip.max_norm: …").
double ClipGradNorm(Eigen::Ref<Eigen::VectorXf> grads, double max_norm);
// One norm over the gradients of several networks (e.g. an actor and a critic under one optimiser).
double ClipGradNorm(std::initializer_list<Mlp*> nets, double max_norm);

// τ ∈ [0, 1] ("polyak.tau"); the networks must have one architecture ("polyak.target.*").
void PolyakUpdate(const Mlp& online, Mlp& target, double tau);

}  // namespace mnemo::nn
