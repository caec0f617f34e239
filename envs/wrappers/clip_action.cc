#include "envs/wrappers/clip_action.h"

#include <algorithm>

#include "core/errors.h"

namespace mnemo::envs {

ClipAction::ClipAction(std::unique_ptr<Env> inner) : Wrapper(std::move(inner)) {
  if (inner_->action_space().is_discrete())
    ThrowInvalid("ClipAction", "needs a Box action space (" + inner_->id() + " has " +
                                   inner_->action_space().ToString() + ")");
}

Eigen::VectorXd ClipAction::Transform(const Eigen::VectorXd& action) const {
  const Space& space = inner_->action_space();
  ValidateAction(space, action, inner_->id());  // size and finiteness: NaN cannot be clipped
  Eigen::VectorXd clipped(action.size());
  for (Eigen::Index i = 0; i < action.size(); ++i)
    clipped(i) = std::clamp(action(i), space.low()(i), space.high()(i));  // np.clip
  return clipped;
}

StepResult ClipAction::Step(const Eigen::VectorXd& action) {
  return inner_->Step(Transform(action));
}

}  // namespace mnemo::envs
