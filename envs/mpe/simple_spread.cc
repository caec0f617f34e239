#include "envs/mpe/simple_spread.h"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/float32.h"

namespace mnemo::envs {
namespace {

constexpr double kMpeLogE2 = 0.693147180559945309417232121458176568;  // numpy's NPY_LOGE2

// numpy's logaddexp(0, x) (npy_logaddexp): softplus(x) = log(1 + e^x), branch for branch.
double MpeNumpySoftplus(double x) {
  if (x == 0.0) return 0.0 + kMpeLogE2;
  const double tmp = 0.0 - x;
  if (tmp > 0.0) return 0.0 + std::log1p(std::exp(-tmp));
  if (tmp <= 0.0) return x + std::log1p(std::exp(tmp));
  return std::numeric_limits<double>::quiet_NaN();
}

// np.sqrt(np.sum(np.square(a − b))) for 2-vectors: (0 + dx²) + dy².
double MpeNumpyDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = a - b;
  return std::sqrt((0.0 + d.x() * d.x()) + d.y() * d.y());
}

bool MpeIsV3(const SimpleSpreadOptions& options) {
  return options.variant == SimpleSpreadOptions::Variant::kPettingZooV3;
}

}  // namespace

double NumpySum(const double* values, int n) {
  if (n < 8) {
    double res = 0.0;
    for (int i = 0; i < n; ++i) res += values[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = values[j];
    int i = 8;
    for (; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; ++j) r[j] += values[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += values[i];
    return res;
  }
  int n2 = n / 2;
  n2 -= n2 % 8;
  return NumpySum(values, n2) + NumpySum(values + n2, n - n2);
}

SimpleSpreadOptions SimpleSpreadOptions::MappoDefaults() {
  return SimpleSpreadOptions{};
}

SimpleSpreadOptions SimpleSpreadOptions::PettingZooV3Defaults() {
  SimpleSpreadOptions options;
  options.variant = Variant::kPettingZooV3;
  return options;
}

void SimpleSpreadOptions::Read(OptionReader& reader) {
  reader.Read("num_agents", &num_agents);
  if (MpeIsV3(*this)) {
    num_landmarks = num_agents;  // PettingZoo: L = N
    reader.Read("max_cycles", &episode_length);
    reader.Read("local_ratio", &local_ratio);
  } else {
    reader.Read("num_landmarks", &num_landmarks);
    reader.Read("episode_length", &episode_length);
  }
}

void SimpleSpreadOptions::Validate(const std::string& env_id) const {
  if (num_agents < 1 || num_agents > 1000)
    ThrowInvalid(env_id + " num_agents",
                 "must be in [1, 1000] (got " + std::to_string(num_agents) + ")");
  if (num_landmarks < 1 || num_landmarks > 1000)
    ThrowInvalid(env_id + " num_landmarks",
                 "must be in [1, 1000] (got " + std::to_string(num_landmarks) + ")");
  if (MpeIsV3(*this) && num_landmarks != num_agents)
    ThrowInvalid(env_id + " num_landmarks",
                 "must equal num_agents = " + std::to_string(num_agents) +
                     " in PettingZoo's simple_spread_v3 (got " + std::to_string(num_landmarks) +
                     ")");
  if (episode_length < 1)
    ThrowInvalid(env_id + (MpeIsV3(*this) ? " max_cycles" : " episode_length"),
                 "must be >= 1 (got " + std::to_string(episode_length) + ")");
  RequireInRange(local_ratio, 0.0, 1.0, env_id + " local_ratio");
}

SimpleSpread::SimpleSpread(const SimpleSpreadOptions& options) : options_(options) {
  options_.Validate(options_.variant == SimpleSpreadOptions::Variant::kPettingZooV3
                        ? "mpe/simple_spread_v3"
                        : "mpe/simple_spread");
  const double inf = std::numeric_limits<double>::infinity();
  const DType dtype = MpeIsV3(options_) ? DType::kFloat32 : DType::kFloat64;
  observation_space_ = Space::Box(obs_dim(), -inf, inf, dtype);
  action_space_ = Space::Discrete(kNumActions);
  state_space_ = Space::Box(options_.num_agents * obs_dim(), -inf, inf, dtype);
  agent_pos_.assign(options_.num_agents, Eigen::Vector2d::Zero());
  agent_vel_.assign(options_.num_agents, Eigen::Vector2d::Zero());
  landmark_pos_.assign(options_.num_landmarks, Eigen::Vector2d::Zero());
  force_.assign(options_.num_agents, Eigen::Vector2d::Zero());
}

std::string SimpleSpread::id() const {
  return MpeIsV3(options_) ? "mpe/simple_spread_v3" : "mpe/simple_spread";
}

const Space& SimpleSpread::observation_space(int agent) const {
  if (agent < 0 || agent >= num_agents())
    ThrowInvalid(id() + " agent", "index " + std::to_string(agent) + " not in [0, " +
                                      std::to_string(num_agents()) + ")");
  return observation_space_;
}

const Space& SimpleSpread::action_space(int agent) const {
  if (agent < 0 || agent >= num_agents())
    ThrowInvalid(id() + " agent", "index " + std::to_string(agent) + " not in [0, " +
                                      std::to_string(num_agents()) + ")");
  return action_space_;
}

std::vector<Eigen::VectorXd> SimpleSpread::Reset(std::optional<std::uint64_t> seed) {
  if (seed || !seeded_) {  // the very first reset of an unseeded task uses seed 0
    if (MpeIsV3(options_))
      pcg_.Seed(seed.value_or(0));  // gymnasium's seeding.np_random(seed)
    else
      rng_.Seed(seed.value_or(0), "mpe/simple_spread seed");  // np.random.seed(seed)
    seeded_ = true;
  }
  current_step_ = 0;
  // §A2: agents p_i ← U(−1,1)² (x then y), v_i ← 0; then landmarks q_l ← scale·U(−1,1)².
  // numpy's legacy uniform(low, high) = low + (high − low)·random_sample().
  // numpy's Generator.uniform is the same formula on Generator.random().
  auto uniform = [&] {
    return -1.0 + 2.0 * (MpeIsV3(options_) ? pcg_.RandomDouble() : rng_.RandomSample());
  };
  for (int i = 0; i < num_agents(); ++i) {
    const double x = uniform();
    const double y = uniform();
    agent_pos_[i] = Eigen::Vector2d(x, y);
    agent_vel_[i].setZero();
  }
  const double scale = MpeIsV3(options_) ? 1.0 : 0.8;  // MAPPO: 0.8·np.random.uniform(−1, 1, 2)
  for (int l = 0; l < num_landmarks(); ++l) {
    const double x = uniform();
    const double y = uniform();
    landmark_pos_[l] =
        MpeIsV3(options_) ? Eigen::Vector2d(x, y) : Eigen::Vector2d(scale * x, scale * y);
  }
  return Observations();
}

Eigen::Vector2d SimpleSpread::ActionForce(int action) const {
  // MAPPO one-hot path: u = 5·(a1 − a2, a3 − a4); PettingZoo: 1 −x, 2 +x, 3 −y, 4 +y (§A3).
  const double sign = MpeIsV3(options_) ? -1.0 : 1.0;
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
  switch (action) {
    case 1:
      u.x() = sign;
      break;
    case 2:
      u.x() = -sign;
      break;
    case 3:
      u.y() = sign;
      break;
    case 4:
      u.y() = -sign;
      break;
    default:
      break;
  }
  return (kSensitivity * u) * kMass;  // force factor mass·5 (accel unset)
}

MultiAgentStepResult SimpleSpread::StepIndices(const std::vector<int>& actions) {
  std::vector<Eigen::VectorXd> as(actions.size());
  for (std::size_t i = 0; i < actions.size(); ++i)
    as[i] = Eigen::VectorXd::Constant(1, static_cast<double>(actions[i]));
  return Step(as);
}

MultiAgentStepResult SimpleSpread::Step(const std::vector<Eigen::VectorXd>& actions) {
  ValidateMultiAgentActions(*this, actions);
  const int n = num_agents();
  // §A4 step 1: the action force (landmarks have none).
  for (int i = 0; i < n; ++i) force_[i] = ActionForce(static_cast<int>(actions[i](0)));
  // Step 2: contact forces for agent pairs a < b (landmarks do not collide), F ← f + F.
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const Eigen::Vector2d d = agent_pos_[a] - agent_pos_[b];
      const double r = MpeNumpyDistance(agent_pos_[a], agent_pos_[b]);
      if (!(r > 0.0) || !std::isfinite(r))
        throw SimulationError(id() + ": agents " + std::to_string(a) + " and " + std::to_string(b) +
                              " coincide (distance " + FormatNumber(r) +
                              "), the contact force is undefined");
      const double r_min = kAgentSize + kAgentSize;
      const double penetration = MpeNumpySoftplus(-(r - r_min) / kContactMargin) * kContactMargin;
      const Eigen::Vector2d f = ((kContactForce * d) / r) * penetration;  // 100·d/r·pen
      const double ratio = kMass / kMass;                                 // m_b / m_a
      force_[a] = ratio * f + force_[a];
      force_[b] = (-(1.0 / ratio) * f) + force_[b];
    }
  // Step 3: integration, semi-implicit (MAPPO) or position first (PettingZoo ≥ 1.23.0).
  for (int i = 0; i < n; ++i) {
    if (MpeIsV3(options_)) agent_pos_[i] = agent_pos_[i] + agent_vel_[i] * kDt;
    agent_vel_[i] = agent_vel_[i] * (1.0 - kDamping);
    agent_vel_[i] = agent_vel_[i] + (force_[i] / kMass) * kDt;
    if (!MpeIsV3(options_)) agent_pos_[i] = agent_pos_[i] + agent_vel_[i] * kDt;
  }
  ++current_step_;

  MultiAgentStepResult result;
  // §A6: D accumulated landmark by landmark, rew ← rew − min_j ||p_j − q_l||.
  double neg_distance = 0.0;
  for (int l = 0; l < num_landmarks(); ++l) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j)
      nearest = std::min(nearest, MpeNumpyDistance(agent_pos_[j], landmark_pos_[l]));
    neg_distance -= nearest;
  }
  const double r_min = kAgentSize + kAgentSize;
  std::vector<double> individual(n);
  for (int i = 0; i < n; ++i) {
    // MAPPO: rew ← −D, then −1 for every j with a collision, j = i included; v3: ℓ_i from 0,
    // j ≠ i.
    double rew = MpeIsV3(options_) ? 0.0 : neg_distance;
    for (int j = 0; j < n; ++j) {
      if (MpeIsV3(options_) && j == i) continue;
      if (MpeNumpyDistance(agent_pos_[j], agent_pos_[i]) < r_min) rew -= 1.0;
    }
    individual[i] = rew;
  }
  result.rewards.resize(n);
  if (MpeIsV3(options_)) {
    const double ratio = options_.local_ratio;
    for (int i = 0; i < n; ++i) {
      result.rewards(i) = neg_distance * (1.0 - ratio) + individual[i] * ratio;
      result.info["local_reward_" + std::to_string(i)] = individual[i];
    }
    result.info["global_reward"] = neg_distance;
  } else {
    const double shared = NumpySum(individual.data(), n);  // np.sum(reward_n)
    result.rewards.setConstant(shared);
    for (int i = 0; i < n; ++i)
      result.info["individual_reward_" + std::to_string(i)] = individual[i];
  }
  // §A7: the team is done on step episode_length (a horizon: truncated).
  result.truncated = current_step_ >= options_.episode_length;
  result.observations = Observations();
  return result;
}

Eigen::VectorXd SimpleSpread::Observation(int agent) const {
  if (agent < 0 || agent >= num_agents())
    ThrowInvalid(id() + " agent", "index " + std::to_string(agent) + " not in [0, " +
                                      std::to_string(num_agents()) + ")");
  // §A5: [v_i, p_i, q_l − p_i for each l, p_j − p_i for each j ≠ i, c_j = 0 for each j ≠ i].
  Eigen::VectorXd o = Eigen::VectorXd::Zero(obs_dim());
  const Eigen::Vector2d& p = agent_pos_[agent];
  int k = 0;
  auto put = [&](const Eigen::Vector2d& x) {
    o(k++) = x.x();
    o(k++) = x.y();
  };
  put(agent_vel_[agent]);
  put(p);
  for (const Eigen::Vector2d& q : landmark_pos_) put(q - p);
  for (int j = 0; j < num_agents(); ++j)
    if (j != agent) put(agent_pos_[j] - p);
  // The comm states c_j of the other agents stay the structural zeros (silent agents).
  return MpeIsV3(options_) ? RoundToFloat32(o) : o;  // PettingZoo: .astype(np.float32)
}

std::vector<Eigen::VectorXd> SimpleSpread::Observations() const {
  std::vector<Eigen::VectorXd> out(num_agents());
  for (int i = 0; i < num_agents(); ++i) out[i] = Observation(i);
  return out;
}

Eigen::VectorXd SimpleSpread::State() const {
  // §A8: share_obs = [o_0, …, o_{N−1}].
  Eigen::VectorXd s(num_agents() * obs_dim());
  for (int i = 0; i < num_agents(); ++i) s.segment(i * obs_dim(), obs_dim()) = Observation(i);
  return s;
}

void SimpleSpread::SetState(const std::vector<Eigen::Vector2d>& agent_positions,
                            const std::vector<Eigen::Vector2d>& agent_velocities,
                            const std::vector<Eigen::Vector2d>& landmark_positions) {
  RequireSize(static_cast<Eigen::Index>(agent_positions.size()), num_agents(),
              id() + " SetState agent_positions");
  RequireSize(static_cast<Eigen::Index>(agent_velocities.size()), num_agents(),
              id() + " SetState agent_velocities");
  RequireSize(static_cast<Eigen::Index>(landmark_positions.size()), num_landmarks(),
              id() + " SetState landmark_positions");
  for (int i = 0; i < num_agents(); ++i) {
    RequireFinite(agent_positions[i],
                  id() + " SetState agent_positions[" + std::to_string(i) + "]");
    RequireFinite(agent_velocities[i],
                  id() + " SetState agent_velocities[" + std::to_string(i) + "]");
  }
  for (int l = 0; l < num_landmarks(); ++l)
    RequireFinite(landmark_positions[l],
                  id() + " SetState landmark_positions[" + std::to_string(l) + "]");
  agent_pos_ = agent_positions;
  agent_vel_ = agent_velocities;
  landmark_pos_ = landmark_positions;
  current_step_ = 0;
  seeded_ = true;
}

}  // namespace mnemo::envs
