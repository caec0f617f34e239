#include "envs/wrappers/normalize_observation.h"

#include <cmath>
#include <istream>
#include <limits>
#include <ostream>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

constexpr char kNormalizeObservationName[] = "NormalizeObservation statistics";

const Space& CheckedBox(const Env& inner) {
  if (inner.observation_space().is_discrete())
    ThrowInvalid("NormalizeObservation", "needs a Box observation space (" + inner.id() + " has " +
                                             inner.observation_space().ToString() + ")");
  return inner.observation_space();
}

}  // namespace

NormalizeObservation::NormalizeObservation(std::unique_ptr<Env> inner, double epsilon)
    : Wrapper(std::move(inner)),
      observation_space_(Space::Box(CheckedBox(*inner_).dim(),
                                    -std::numeric_limits<double>::infinity(),
                                    std::numeric_limits<double>::infinity(),
                                    inner_->observation_space().dtype())),
      epsilon_(epsilon),
      obs_rms_(inner_->observation_space().dim()) {
  if (!(epsilon >= 0.0) || !std::isfinite(epsilon))
    ThrowInvalid("NormalizeObservation.epsilon",
                 "must be finite and >= 0 (got " + FormatNumber(epsilon) + ")");
}

Eigen::VectorXd NormalizeObservation::Normalize(const Eigen::VectorXd& x) {
  if (update_) obs_rms_.Update(x);
  Eigen::VectorXd normalized(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i)  // (x − mean) / sqrt(var + ε)
    normalized(i) = (x(i) - obs_rms_.mean()(i)) / std::sqrt(obs_rms_.var()(i) + epsilon_);
  return normalized;
}

Eigen::VectorXd NormalizeObservation::Reset(std::optional<std::uint64_t> seed) {
  return Normalize(inner_->Reset(seed));
}

StepResult NormalizeObservation::Step(const Eigen::VectorXd& action) {
  StepResult result = inner_->Step(action);
  result.observation = Normalize(result.observation);
  return result;
}

void NormalizeObservation::SaveStatistics(std::ostream& out) const {
  out << "normalize_observation 1\n";
  obs_rms_.Save(out);
}

void NormalizeObservation::LoadStatistics(std::istream& in) {
  stats_io::ExpectHeader(in, kNormalizeObservationName, "normalize_observation");
  obs_rms_.Load(in, kNormalizeObservationName);
}

}  // namespace mnemo::envs
