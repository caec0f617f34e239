#include "envs/env.h"

#include <cmath>

#include "core/errors.h"

namespace mnemo::envs {

void ValidateAction(const Space& space, const Eigen::VectorXd& action, const std::string& env_id) {
  const std::string field = env_id + " action";
  if (action.size() != space.dim())
    ThrowInvalid(field, "expected " + std::to_string(space.dim()) + " entries (got " +
                            std::to_string(action.size()) + ")");
  for (Eigen::Index i = 0; i < action.size(); ++i)
    if (!std::isfinite(action(i)))
      ThrowInvalid(field + "[" + std::to_string(i) + "]",
                   "must be finite (got " + FormatNumber(action(i)) + ")");
  if (space.is_discrete() && !space.Contains(action))
    ThrowInvalid(field, "expected an integer in [0, " + std::to_string(space.n()) + ") (got " +
                            FormatNumber(action(0)) + ")");
}

}  // namespace mnemo::envs
