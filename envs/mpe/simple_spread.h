// mpe/simple_spread and mpe/simple_spread_v3: the particle-world task "Spread" (cooperative
// navigation), specs/mpe-mappo.md Part A.
//   mpe/simple_spread     as the MAPPO code (marlbenchmark/on-policy) runs it (§A1–§A8):
//     reset   agents at U(−1,1)², landmarks at 0.8·U(−1,1)², all at rest; the draws come from
//             numpy's legacy RandomState (MT19937), agents then landmarks, x before y, so
//             Reset(s) = np.random.seed(s); env.reset() (§A2).
//     action  Discrete(5) per agent: 0 none, 1 +x, 2 −x, 3 +y, 4 −y, force 5 (§A3, column 1).
//     physics F_i = u_i + Σ contact forces (agent pairs a < b, f = 100·(d/r)·k·softplus((0.3−r)/k),
//             k = 0.001); v ← 0.75·v + F·dt; p ← p + v·dt (new v), dt = 0.1 (§A4).
//     obs     [v_i, p_i, q_l − p_i (l = 0..L−1), p_j − p_i (j ≠ i), c_j = 0 (j ≠ i)], length
//             4 + 2L + 4(N−1) = 18 for N = L = 3, float64 (§A5).
//     reward  r_i = −Σ_l min_j ||p_j − q_l|| − Σ_j [||p_j − p_i|| < 0.3] (j = i included: −1 per
//             step, §A6); every agent receives R = Σ_i r_i (numpy's np.sum), info holds
//             individual_reward_<i> = r_i.
//     horizon truncated (the team's one done) on step episode_length (25), §A7.
//   mpe/simple_spread_v3  with PettingZoo 1.25.0's differences (§A9): landmarks at U(−1,1)²,
//     N = L, action labels 1 −x, 2 +x, 3 −y, 4 +y, positions move with the OLD velocity before it
//     is updated, reward (1 − local_ratio)·g + local_ratio·ℓ_i with g = −Σ_l min_j ||p_j − q_l||
//     and ℓ_i = −#{j ≠ i : ||p_j − p_i|| < 0.3}, per agent (not summed), observations rounded to
//     float32, truncation after max_cycles (= episode_length) steps; draws from numpy's
//     Generator(PCG64(SeedSequence(seed))) (envs/mpe/numpy_pcg64.h), as gymnasium's
//     seeding.np_random(seed) that PettingZoo's reset(seed) uses; any 64-bit seed.
// State() = [o_0, …, o_{N−1}] (share_obs, §A8). Coincident agents (r = 0, where the original
// divides by zero) throw SimulationError and leave the state untouched.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/numpy_random.h"
#include "envs/mpe/multi_agent_env.h"
#include "envs/mpe/numpy_pcg64.h"
#include "envs/options.h"

namespace mnemo::envs {

struct SimpleSpreadOptions {
  enum class Variant { kMappo, kPettingZooV3 };
  Variant variant = Variant::kMappo;
  int num_agents = 3;        // N ≥ 1 (MAPPO script 3; PettingZoo's N, default 3)
  int num_landmarks = 3;     // L ≥ 1; MAPPO: independent of N; v3: must equal N
  int episode_length = 25;   // world_length (MAPPO script 25) / max_cycles (PettingZoo 25), ≥ 1
  double local_ratio = 0.5;  // v3 only, in [0, 1] (PettingZoo default 0.5)

  static SimpleSpreadOptions MappoDefaults();         // on-policy train_mpe_spread.sh
  static SimpleSpreadOptions PettingZooV3Defaults();  // simple_spread_v3.parallel_env()

  // Reads num_agents, num_landmarks, episode_length (MAPPO) or max_cycles (v3), local_ratio (v3).
  void Read(OptionReader& reader);
  void Validate(const std::string& env_id) const;  // throws InvalidArgument naming the field
};

class SimpleSpread : public MultiAgentEnv {
 public:
  static constexpr double kDt = 0.1;
  static constexpr double kDamping = 0.25;
  static constexpr double kContactForce = 100.0;
  static constexpr double kContactMargin = 0.001;
  static constexpr double kAgentSize = 0.15;
  static constexpr double kLandmarkSize = 0.05;
  static constexpr double kMass = 1.0;
  static constexpr double kSensitivity = 5.0;
  static constexpr int kNumActions = 5;

  explicit SimpleSpread(const SimpleSpreadOptions& options = {});

  std::string id() const override;
  int num_agents() const override { return options_.num_agents; }
  const Space& observation_space(int agent) const override;
  const Space& action_space(int agent) const override;
  const Space& state_space() const override { return state_space_; }
  int horizon() const override { return options_.episode_length; }

  std::vector<Eigen::VectorXd> Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  MultiAgentStepResult Step(const std::vector<Eigen::VectorXd>& actions) override;
  Eigen::VectorXd State() const override;

  // Convenience: one action index per agent.
  MultiAgentStepResult StepIndices(const std::vector<int>& actions);

  int num_landmarks() const { return options_.num_landmarks; }
  int obs_dim() const { return 4 + 2 * options_.num_landmarks + 4 * (options_.num_agents - 1); }
  int current_step() const { return current_step_; }
  const SimpleSpreadOptions& options() const { return options_; }
  const std::vector<Eigen::Vector2d>& agent_positions() const { return agent_pos_; }
  const std::vector<Eigen::Vector2d>& agent_velocities() const { return agent_vel_; }
  const std::vector<Eigen::Vector2d>& landmark_positions() const { return landmark_pos_; }
  // Agent i's observation of the current state (§A5).
  Eigen::VectorXd Observation(int agent) const;
  std::vector<Eigen::VectorXd> Observations() const;
  // The force agent i's action applies, (5, 0) for index 1 in the MAPPO labelling (§A3).
  Eigen::Vector2d ActionForce(int action) const;

  // Puts the world in a given state (tests, scripted starts): sizes must be N and L and entries
  // finite (InvalidArgument naming the field otherwise); the step counter restarts at 0.
  void SetState(const std::vector<Eigen::Vector2d>& agent_positions,
                const std::vector<Eigen::Vector2d>& agent_velocities,
                const std::vector<Eigen::Vector2d>& landmark_positions);
  minatar::NumpyRandomState& rng() { return rng_; }  // mpe/simple_spread's stream
  mpe::NumpyPcg64& pcg() { return pcg_; }            // mpe/simple_spread_v3's stream

 private:
  SimpleSpreadOptions options_;
  Space observation_space_, action_space_, state_space_;
  minatar::NumpyRandomState rng_;
  mpe::NumpyPcg64 pcg_;
  bool seeded_ = false;
  int current_step_ = 0;
  std::vector<Eigen::Vector2d> agent_pos_, agent_vel_, landmark_pos_;
  std::vector<Eigen::Vector2d> force_;  // per-step scratch
};

// numpy's np.sum of a float64 array (pairwise summation: plain loop below 8 entries, eight
// accumulators up to 128, halving above), bit-exact with numpy's add.reduce.
double NumpySum(const double* values, int n);

}  // namespace mnemo::envs
