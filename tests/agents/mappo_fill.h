// What the MAPPO tests' synthetic rollouts share (mappo_test.cc, mappo_recurrent_test.cc): slot t
// of a buffer gets random observations, and share_obs = the env's agents' observations
// concatenated, as the MAPPO runner builds the centralised state (spec A8).
#pragma once
#include "agents/mappo/mappo.h"
#include "core/rng.h"

namespace mnemo::agents::testing {

inline void MappoFillObservations(MappoBuffer& buf, int obs_dim, int t, Rng& rng) {
  const int n = buf.num_agents(), e = buf.num_envs(), d = obs_dim;
  auto obs = buf.obs(t);
  for (int c = 0; c < obs.cols(); ++c)
    for (int k = 0; k < d; ++k) obs(k, c) = static_cast<float>(rng.Normal());
  auto share = buf.share_obs(t);
  for (int env = 0; env < e; ++env)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) share.block(j * d, env * n + i, d, 1) = obs.col(env * n + j);
}

}  // namespace mnemo::agents::testing
