#include "agents/nn/param_ops.h"

#include <cmath>

#include "agents/nn/elementwise.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

double SumOfSquares(const Eigen::Ref<const Eigen::VectorXf>& g) {
  return g.cast<double>().squaredNorm();  // Σ g², in double
}

// The clip coefficient c = max_norm / (‖g‖ + 1e-6), or 1 when no clipping is due.
float ClipCoefficient(double total_norm, double max_norm) {
  const double c = max_norm / (total_norm + 1e-6);
  return c < 1.0 ? static_cast<float>(c) : 1.0f;
}

}  // namespace

double ClipGradNorm(Eigen::Ref<Eigen::VectorXf> grads, double max_norm) {
  RequirePositive(max_norm, "clip.max_norm");
  const double norm = std::sqrt(SumOfSquares(grads));  // ‖g‖₂
  const float c = ClipCoefficient(norm, max_norm);
  if (c < 1.0f) grads *= c;  // g ← c g
  return norm;
}

double ClipGradNorm(std::initializer_list<Mlp*> nets, double max_norm) {
  RequirePositive(max_norm, "clip.max_norm");
  double sum = 0.0;
  for (Mlp* net : nets) sum += SumOfSquares(net->grads());  // Σ over every network
  const double norm = std::sqrt(sum);
  const float c = ClipCoefficient(norm, max_norm);
  if (c < 1.0f)
    for (Mlp* net : nets) net->grads() *= c;
  return norm;
}

void PolyakUpdate(const Mlp& online, Mlp& target, double tau) {
  RequireInRange(tau, 0.0, 1.0, "polyak.tau");
  target.RequireSameArchitecture(online, "polyak.target");
  const float t = static_cast<float>(tau);
  const float one_minus_t = static_cast<float>(1.0 - tau);
  // θ' ← τ θ + (1 − τ) θ'
  elementwise::Polyak(target.params().data(), online.params().data(),
                      static_cast<std::size_t>(target.num_params()), t, one_minus_t);
}

}  // namespace mnemo::nn
