#include "envs/wrappers/rescale_action.h"

#include <cmath>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

// The new Box, after checking the preconditions.
Space RescaledSpace(const Env& inner,
                    const Eigen::VectorXd& min_action,
                    const Eigen::VectorXd& max_action) {
  const Space& space = inner.action_space();
  if (space.is_discrete())
    ThrowInvalid("RescaleAction",
                 "needs a Box action space (" + inner.id() + " has " + space.ToString() + ")");
  if (!space.bounded())
    ThrowInvalid("RescaleAction",
                 "needs finite inner bounds (" + inner.id() + " has " + space.ToString() + ")");
  const std::string dim = std::to_string(space.dim());
  if (min_action.size() != space.dim())
    ThrowInvalid("RescaleAction.min_action",
                 "expected " + dim + " entries (got " + std::to_string(min_action.size()) + ")");
  if (max_action.size() != space.dim())
    ThrowInvalid("RescaleAction.max_action",
                 "expected " + dim + " entries (got " + std::to_string(max_action.size()) + ")");
  for (Eigen::Index i = 0; i < min_action.size(); ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    if (!std::isfinite(min_action(i)) || !std::isfinite(max_action(i)) ||
        !(min_action(i) < max_action(i)))
      ThrowInvalid("RescaleAction.min_action" + index, "need finite min_action < max_action (got " +
                                                           FormatNumber(min_action(i)) + ", " +
                                                           FormatNumber(max_action(i)) + ")");
  }
  Space rescaled = Space::Box(min_action, max_action, space.dtype());
  for (Eigen::Index i = 0; i < min_action.size(); ++i)  // float32 rounding may merge them
    if (!(rescaled.low()(i) < rescaled.high()(i)))
      ThrowInvalid("RescaleAction.min_action[" + std::to_string(i) + "]",
                   "min_action and max_action round to the same " +
                       std::string(ToString(space.dtype())) + " value");
  return rescaled;
}

}  // namespace

RescaleAction::RescaleAction(std::unique_ptr<Env> inner, double min_action, double max_action)
    : Wrapper(std::move(inner)),
      action_space_(
          RescaledSpace(*inner_,
                        Eigen::VectorXd::Constant(inner_->action_space().dim(), min_action),
                        Eigen::VectorXd::Constant(inner_->action_space().dim(), max_action))) {}

RescaleAction::RescaleAction(std::unique_ptr<Env> inner,
                             const Eigen::VectorXd& min_action,
                             const Eigen::VectorXd& max_action)
    : Wrapper(std::move(inner)), action_space_(RescaledSpace(*inner_, min_action, max_action)) {}

Eigen::VectorXd RescaleAction::Transform(const Eigen::VectorXd& action) const {
  ValidateAction(action_space_, action, id());
  const Space& inner_space = inner_->action_space();
  Eigen::VectorXd mapped(action.size());
  for (Eigen::Index i = 0; i < action.size(); ++i) {
    const double min = action_space_.low()(i), max = action_space_.high()(i);
    const double t = (action(i) - min) / (max - min);  // position in [min, max]
    mapped(i) = std::lerp(inner_space.low()(i), inner_space.high()(i), t);  // low + (high − low)·t
  }
  return mapped;
}

StepResult RescaleAction::Step(const Eigen::VectorXd& action) {
  return inner_->Step(Transform(action));
}

}  // namespace mnemo::envs
