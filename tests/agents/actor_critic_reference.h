// Test helpers shared by the DDPG and TD3 tests: an independent double-precision forward pass of
// an agents/nn Mlp (from its flat θ and documented layout, not from its own Forward), random
// minibatches, bit comparison and error capture.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstring>
#include <string>

#include "agents/buffers/replay_buffer.h"
#include "agents/nn/mlp.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::testing {

// y = f_θ(x) in double for a network of `net`'s architecture with parameters `theta` (the layout
// of mlp.h: per layer W (out × in, column-major) then b).
inline Eigen::VectorXd ForwardDouble(const nn::Mlp& net,
                                     const Eigen::VectorXd& theta,
                                     const Eigen::VectorXd& x) {
  Eigen::VectorXd h = x;
  Eigen::Index offset = 0;
  const int layers = net.num_layers();
  for (int l = 0; l < layers; ++l) {
    const int in = net.layer_in(l), out = net.layer_out(l);
    const Eigen::Map<const Eigen::MatrixXd> w(theta.data() + offset, out, in);
    offset += static_cast<Eigen::Index>(out) * in;
    const Eigen::Map<const Eigen::VectorXd> b(theta.data() + offset, out);
    offset += out;
    Eigen::VectorXd z = w * h + b;
    if (l + 1 < layers) {
      switch (net.options().activation) {
        case nn::Activation::kRelu:
          z = z.cwiseMax(0.0);
          break;
        case nn::Activation::kTanh:
          z = z.array().tanh().matrix();
          break;
        case nn::Activation::kLeakyRelu:
          z = z.cwiseMax(0.01 * z);
          break;
        case nn::Activation::kIdentity:
          break;
      }
    } else {
      const nn::MlpOptions& o = net.options();
      if (o.head == nn::OutputHead::kTanh) z = z.array().tanh().matrix();
      if (o.head == nn::OutputHead::kScaledTanh)
        for (Eigen::Index j = 0; j < z.size(); ++j) {
          const double lo = o.action_low[static_cast<std::size_t>(j)];
          const double hi = o.action_high[static_cast<std::size_t>(j)];
          z[j] = (hi + lo) / 2.0 + (hi - lo) / 2.0 * std::tanh(z[j]);
        }
    }
    h = std::move(z);
  }
  return h;
}

inline Eigen::VectorXd ForwardDouble(const nn::Mlp& net, const Eigen::VectorXd& x) {
  return ForwardDouble(net, net.params().cast<double>(), x);
}

// Q(s, a) in double for a critic on [s; a].
inline double QDouble(const nn::Mlp& critic, const Eigen::VectorXd& s, const Eigen::VectorXd& a) {
  Eigen::VectorXd sa(s.size() + a.size());
  sa << s, a;
  return ForwardDouble(critic, sa)(0);
}

// A minibatch with N(0, 1) states, actions uniform in [low, high], N(0, 1) rewards and each
// transition terminated with probability p_terminated.
inline agents::ReplayBatch RandomBatch(int obs_dim,
                                       const Eigen::VectorXd& low,
                                       const Eigen::VectorXd& high,
                                       Eigen::Index b,
                                       Rng& rng,
                                       double p_terminated = 0.25) {
  const int act = static_cast<int>(low.size());
  agents::ReplayBatch batch(obs_dim, act, b);
  for (Eigen::Index i = 0; i < b; ++i) {
    for (int j = 0; j < obs_dim; ++j) batch.obs(j, i) = static_cast<float>(rng.Normal());
    for (int j = 0; j < act; ++j)
      batch.action(j, i) = static_cast<float>(rng.Uniform(low[j], high[j]));
    batch.reward(0, i) = static_cast<float>(rng.Normal());
    for (int j = 0; j < obs_dim; ++j) batch.next_obs(j, i) = static_cast<float>(rng.Normal());
    batch.terminated(0, i) = rng.Uniform01() < p_terminated ? 1.0f : 0.0f;
  }
  return batch;
}

// Same bits (not just ==, which equates +0 and −0).
inline bool BitsEqual(const Eigen::Ref<const Eigen::VectorXf>& a,
                      const Eigen::Ref<const Eigen::VectorXf>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(float)) == 0;
}

// The message of the InvalidArgument that f throws, or a marker when it throws none.
template <class F>
std::string InvalidArgumentOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no InvalidArgument)";
}

}  // namespace mnemo::testing
