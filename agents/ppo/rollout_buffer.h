// PPO's on-policy storage: T steps × N envs, preallocated at construction (CleanRL's `obs`,
// `actions`, `logprobs`, `rewards`, `dones`, `values` tensors, with `dones` split into terminated
// and truncated, plus the value of a truncated episode's final observation).
//
// Layout: every quantity is a float matrix with one column per (t, e), column t·N + e (CleanRL's
// `reshape(-1)` of a (T, N, …) tensor), so step t's N columns are contiguous: the loop writes a
// whole vector-env step with `obs(t) = …`, and the flattened batch is the matrix itself.
//   obs           obs_dim × TN    s_t
//   actions       action_dim × TN a_t (categorical: 1 row holding the index)
//   log_probs     1 × TN          log π_θold(a_t|s_t)
//   values        1 × TN          V(s_t)
//   rewards       1 × TN          r_t
//   terminated    1 × TN          d_t ∈ {0, 1}, returned by the step that took a_t
//   truncated     1 × TN          u_t ∈ {0, 1}
//   final_values  1 × TN          V(s_final) where u_t and not d_t (read nowhere else)
//   last_values   1 × N           V(s_T), the observation after the rollout's last step
//   advantages    1 × TN          GAE(γ, λ) (gae.h), filled by ComputeAdvantages
//   returns       1 × TN          A + V
// Minibatches: Shuffle(rng) draws a uniform permutation of 0 … TN − 1 into indices() by
// Fisher–Yates from the top (for i = TN − 1 … 1: j = rng.Below(i + 1), swap(π_i, π_j)), starting
// from the identity each time (CleanRL shuffles `b_inds` in place, epoch after epoch; starting
// from the identity makes an epoch's permutation depend on the Rng alone, which a resume inside
// an update needs). Minibatch m of size M is indices()[m·M … m·M + M − 1].
// Nothing here allocates after construction.
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <vector>

#include "core/rng.h"

namespace mnemo::agents {

class RolloutBuffer {
 public:
  // num_steps, num_envs, obs_dim, action_dim >= 1 (InvalidArgument "rollout_buffer.<field>").
  RolloutBuffer(int num_steps, int num_envs, int obs_dim, int action_dim);

  int num_steps() const { return num_steps_; }
  int num_envs() const { return num_envs_; }
  int obs_dim() const { return static_cast<int>(obs_.rows()); }
  int action_dim() const { return static_cast<int>(actions_.rows()); }
  Eigen::Index size() const { return obs_.cols(); }  // T·N

  // Step t's N columns of each quantity (0 <= t < T; MNEMO_CHECK).
  auto obs(int t) { return obs_.middleCols(Col(t), num_envs_); }
  auto actions(int t) { return actions_.middleCols(Col(t), num_envs_); }
  auto log_probs(int t) { return log_probs_.middleCols(Col(t), num_envs_); }
  auto values(int t) { return values_.middleCols(Col(t), num_envs_); }
  auto rewards(int t) { return rewards_.middleCols(Col(t), num_envs_); }
  auto terminated(int t) { return terminated_.middleCols(Col(t), num_envs_); }
  auto truncated(int t) { return truncated_.middleCols(Col(t), num_envs_); }
  auto final_values(int t) { return final_values_.middleCols(Col(t), num_envs_); }
  Eigen::MatrixXf& last_values() { return last_values_; }

  // The flattened batch (see the layout above).
  const Eigen::MatrixXf& obs() const { return obs_; }
  const Eigen::MatrixXf& actions() const { return actions_; }
  const Eigen::MatrixXf& log_probs() const { return log_probs_; }
  const Eigen::MatrixXf& values() const { return values_; }
  const Eigen::MatrixXf& rewards() const { return rewards_; }
  const Eigen::MatrixXf& terminated() const { return terminated_; }
  const Eigen::MatrixXf& truncated() const { return truncated_; }
  const Eigen::MatrixXf& final_values() const { return final_values_; }
  const Eigen::MatrixXf& last_values() const { return last_values_; }
  const Eigen::MatrixXf& advantages() const { return advantages_; }
  const Eigen::MatrixXf& returns() const { return returns_; }
  // Writable flat views, for tests and tools that build a batch directly.
  Eigen::MatrixXf& mutable_obs() { return obs_; }
  Eigen::MatrixXf& mutable_actions() { return actions_; }
  Eigen::MatrixXf& mutable_log_probs() { return log_probs_; }
  Eigen::MatrixXf& mutable_values() { return values_; }
  Eigen::MatrixXf& mutable_rewards() { return rewards_; }
  Eigen::MatrixXf& mutable_terminated() { return terminated_; }
  Eigen::MatrixXf& mutable_truncated() { return truncated_; }
  Eigen::MatrixXf& mutable_final_values() { return final_values_; }
  Eigen::MatrixXf& mutable_advantages() { return advantages_; }
  Eigen::MatrixXf& mutable_returns() { return returns_; }

  // advantages and returns by GAE(γ, λ) (gae.h) from what the rollout stored.
  void ComputeAdvantages(double gamma, double lambda);

  // A fresh uniform permutation into indices() (see the top).
  void Shuffle(Rng& rng);
  const std::vector<int>& indices() const { return indices_; }

  // Every matrix above and the permutation, bit-exact (record tag "MNEMO-RO" v1); Load checks
  // T, N and the dimensions (InvalidArgument "rollout_buffer.<field>") and changes nothing on
  // error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  Eigen::Index Col(int t) const;

  int num_steps_;
  int num_envs_;
  Eigen::MatrixXf obs_, actions_, log_probs_, values_, rewards_, terminated_, truncated_,
      final_values_, last_values_, advantages_, returns_;
  std::vector<int> indices_;
};

}  // namespace mnemo::agents
