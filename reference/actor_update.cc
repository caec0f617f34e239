#include "reference/actor_update.h"

#include <fmt/format.h>

#include <string>

#include "core/errors.h"

namespace mnemo {
namespace {

std::string SampleField(std::size_t i, std::string_view member) {
  return fmt::format("batch[{}].{}", i, member);
}

// A d_a-vector member of sample i: size d_a, finite.
void RequireActionVector(const Eigen::VectorXd& v, Eigen::Index d_a, const std::string& field) {
  RequireSize(v.size(), d_a, field);
  RequireFinite(v, field);
}

}  // namespace

Eigen::VectorXd ActorDirection(ActorUpdateForm form,
                               const std::vector<ActorSample>& batch,
                               const ActionGradientFn& critic_action_gradient) {
  if (form != ActorUpdateForm::kPerturbedCritic && form != ActorUpdateForm::kChainRule &&
      form != ActorUpdateForm::kTargetRegression)
    ThrowInvalid("form", fmt::format("is not an ActorUpdateForm (got {})", static_cast<int>(form)));
  RequireNonEmpty(static_cast<Eigen::Index>(batch.size()), "batch");
  if (form == ActorUpdateForm::kPerturbedCritic && !critic_action_gradient)
    ThrowInvalid("critic_action_gradient", "is required by the perturbed_critic form (got empty)");

  // d_θ × d_a, fixed by the first sample (eq. 33).
  const Eigen::Index d_theta = batch.front().jacobian.rows();
  const Eigen::Index d_a = batch.front().jacobian.cols();
  RequireNonEmpty(d_theta, SampleField(0, "jacobian rows (d_theta)"));
  RequireNonEmpty(d_a, SampleField(0, "jacobian cols (d_a)"));

  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d_theta);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const ActorSample& sample = batch[i];
    const std::string jac_field = SampleField(i, "jacobian");
    RequireSize(sample.jacobian.rows(), d_theta, jac_field + " rows");
    RequireSize(sample.jacobian.cols(), d_a, jac_field + " cols");
    RequireFinite(sample.jacobian, jac_field);

    Eigen::VectorXd h;
    switch (form) {
      case ActorUpdateForm::kPerturbedCritic: {
        RequireActionVector(sample.perturbed, d_a, SampleField(i, "perturbed"));
        // h = ∇_a Q(s, a)|_{a = a_pert} (eq. 12), from the caller's critic.
        h = critic_action_gradient(i, sample.perturbed);
        RequireActionVector(h, d_a, fmt::format("critic_action_gradient(batch[{}])", i));
        break;
      }
      case ActorUpdateForm::kChainRule:
        RequireActionVector(sample.fused, d_a, SampleField(i, "fused"));
        // h = ∇^all(s) = h_t^all(s) (App. E eq. 45–46).
        h = sample.fused;
        break;
      case ActorUpdateForm::kTargetRegression:
        RequireActionVector(sample.action, d_a, SampleField(i, "action"));
        RequireActionVector(sample.perturbed, d_a, SampleField(i, "perturbed"));
        // h = a_pert − π_θ(s) = −∇_a ½‖a − a_pert‖²|_{a = π_θ(s)} (Alg. 2 line 16).
        h = sample.perturbed - sample.action;
        break;
    }
    // Σ_s J_π(s) h(s), J_π(s) = ∇_θ π_θ(s) ∈ R^{d_θ × d_a} (eq. 12, 33; eq. 46 with J h for Jᵀ h).
    sum.noalias() += sample.jacobian * h;
  }
  // g̃ = mean_s J_π(s) h(s), the batch estimate of E_s[·] (eq. 12, 46).
  return sum / static_cast<double>(batch.size());
}

Eigen::VectorXd ActorStep(const Eigen::VectorXd& theta,
                          double eta,
                          const Eigen::VectorXd& direction) {
  RequireNonEmpty(theta.size(), "theta");
  RequireFinite(theta, "theta");
  RequireNonNegative(eta, "eta");
  RequireSize(direction.size(), theta.size(), "direction");
  RequireFinite(direction, "direction");
  // θ_{t+1} = θ_t + η_t g̃ (eq. 12).
  return theta + eta * direction;
}

const char* ToString(ActorUpdateForm form) {
  switch (form) {
    case ActorUpdateForm::kPerturbedCritic:
      return "perturbed_critic";
    case ActorUpdateForm::kChainRule:
      return "chain_rule";
    case ActorUpdateForm::kTargetRegression:
      return "target_regression";
  }
  MNEMO_CHECK(false) << "unknown ActorUpdateForm " << static_cast<int>(form);
  return "";
}

ActorUpdateForm ParseActorUpdateForm(std::string_view name, std::string_view field) {
  if (name == "perturbed_critic") return ActorUpdateForm::kPerturbedCritic;
  if (name == "chain_rule") return ActorUpdateForm::kChainRule;
  if (name == "target_regression") return ActorUpdateForm::kTargetRegression;
  ThrowInvalid(field, fmt::format("must be \"perturbed_critic\", \"chain_rule\" or "
                                  "\"target_regression\" (got \"{}\")",
                                  name));
}

}  // namespace mnemo
