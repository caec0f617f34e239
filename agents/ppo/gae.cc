#include "agents/ppo/gae.h"

#include "core/errors.h"

namespace mnemo::agents {

void ComputeGae(int num_steps,
                int num_envs,
                double gamma,
                double lambda,
                const Eigen::Ref<const Eigen::MatrixXf>& rewards,
                const Eigen::Ref<const Eigen::MatrixXf>& values,
                const Eigen::Ref<const Eigen::MatrixXf>& terminated,
                const Eigen::Ref<const Eigen::MatrixXf>& truncated,
                const Eigen::Ref<const Eigen::MatrixXf>& final_values,
                const Eigen::Ref<const Eigen::MatrixXf>& last_values,
                Eigen::Ref<Eigen::MatrixXf> advantages,
                Eigen::Ref<Eigen::MatrixXf> returns) {
  const Eigen::Index n = static_cast<Eigen::Index>(num_steps) * num_envs;
  for (const auto* m : {&rewards, &values, &terminated, &truncated, &final_values})
    MNEMO_CHECK(m->rows() == 1 && m->cols() == n);
  MNEMO_CHECK(last_values.rows() == 1 && last_values.cols() == num_envs);
  MNEMO_CHECK(advantages.rows() == 1 && advantages.cols() == n && returns.rows() == 1 &&
              returns.cols() == n);
  const auto g = static_cast<float>(gamma);
  const auto gl = static_cast<float>(gamma * lambda);
  for (int e = 0; e < num_envs; ++e) {
    float next_advantage = 0.0f;  // A_{t+1}; A_T = 0
    for (int t = num_steps - 1; t >= 0; --t) {
      const Eigen::Index k = static_cast<Eigen::Index>(t) * num_envs + e;
      const bool term = terminated(0, k) != 0.0f;
      const bool trunc = truncated(0, k) != 0.0f;
      float next_value;  // V⁺_t
      if (term)
        next_value = 0.0f;
      else if (trunc)
        next_value = final_values(0, k);
      else if (t + 1 < num_steps)
        next_value = values(0, k + num_envs);
      else
        next_value = last_values(0, e);
      const float carry = (term || trunc) ? 0.0f : 1.0f;                  // c_t
      const float delta = rewards(0, k) + g * next_value - values(0, k);  // δ_t
      next_advantage = delta + gl * carry * next_advantage;               // A_t
      advantages(0, k) = next_advantage;
      returns(0, k) = next_advantage + values(0, k);  // R_t = A_t + V(s_t)
    }
  }
}

}  // namespace mnemo::agents
