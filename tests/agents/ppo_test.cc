// agents/ppo/ppo: the minibatch loss gradient against central differences of an independent
// double-precision PPO loss on tiny networks (Gaussian and categorical), the clip's zero gradient,
// the Mnemo-π seam (a no-op anchor is bit-identical to none, a ratio anchor is the same as
// replacing the stored log-probs, a penalty's gradient reaches θ), target-KL early stopping,
// determinism, save/load, no allocation in Update, and the options' validation.
#include "agents/ppo/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXf;

PPOOptions TinyOptions() {
  PPOOptions o;
  o.num_envs = 2;
  o.num_steps = 8;
  o.num_minibatches = 2;  // M = 8
  o.update_epochs = 2;
  o.actor_hidden = {3};
  o.critic_hidden = {4};
  o.ent_coef = 0.1;
  o.optimizer.learning_rate = 1e-2;
  o.initial_std = 0.8;
  o.actor_output_gain = 1.0;  // a visible mean, so that its gradient is not tiny
  return o;
}

// A rollout from a made-up environment: random observations, the agent's own samples, a reward
// that depends on the action, and some terminated and truncated steps.
void FillRollout(PPO& ppo, RolloutBuffer& buf, Rng& rng) {
  const int n = buf.num_envs();
  MatrixXf obs(ppo.obs_dim(), n), final_obs(ppo.obs_dim(), n);
  for (int t = 0; t < buf.num_steps(); ++t) {
    for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
    buf.obs(t) = obs;
    MatrixXf a(ppo.action_rows(), n), lp(1, n), v(1, n);
    ppo.Sample(obs, rng, a, lp, v);
    buf.actions(t) = a;
    buf.log_probs(t) = lp;
    buf.values(t) = v;
    for (int e = 0; e < n; ++e) {
      buf.rewards(t)(0, e) = obs(0, e) - 0.5f * a.col(e).squaredNorm();
      buf.terminated(t)(0, e) = (t * n + e) % 7 == 3 ? 1.0f : 0.0f;
      buf.truncated(t)(0, e) = (t * n + e) % 5 == 4 ? 1.0f : 0.0f;
    }
    for (Eigen::Index i = 0; i < final_obs.size(); ++i)
      final_obs.data()[i] = static_cast<float>(rng.Normal());
    MatrixXf fv(1, n);
    ppo.Value(final_obs, fv);
    buf.final_values(t) = fv;
  }
  for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
  ppo.Value(obs, buf.last_values());
}

// y = f(θ, x) in double with plain loops from layers.h's equations (θ: W_l column-major, b_l).
MatrixXd RefForward(const nn::Mlp& net, const std::vector<double>& theta, const MatrixXd& x) {
  MatrixXd h = x;
  std::size_t off = 0;
  for (int l = 0; l < net.num_layers(); ++l) {
    const int in = net.layer_in(l), out = net.layer_out(l);
    MatrixXd z(out, h.cols());
    for (Eigen::Index s = 0; s < h.cols(); ++s)
      for (int i = 0; i < out; ++i) {
        double acc = theta[off + static_cast<std::size_t>(in) * out + i];
        for (int j = 0; j < in; ++j)
          acc += theta[off + static_cast<std::size_t>(j) * out + i] * h(j, s);
        const bool last = l + 1 == net.num_layers();
        if (!last && net.options().activation == nn::Activation::kTanh) acc = std::tanh(acc);
        if (!last && net.options().activation == nn::Activation::kRelu) acc = std::max(acc, 0.0);
        z(i, s) = acc;
      }
    off += static_cast<std::size_t>(in) * out + out;
    h = z;
  }
  return h;
}

std::vector<double> ToDouble(const Eigen::Ref<const Eigen::VectorXf>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

struct Minibatch {
  MatrixXd obs, actions;
  std::vector<double> ratio_logp, adv, ret, old_v;
};

Minibatch Gather(const RolloutBuffer& buf, const std::vector<int>& idx) {
  Minibatch mb;
  const auto m = static_cast<Eigen::Index>(idx.size());
  mb.obs.resize(buf.obs_dim(), m);
  mb.actions.resize(buf.action_dim(), m);
  for (Eigen::Index c = 0; c < m; ++c) {
    const int k = idx[static_cast<std::size_t>(c)];
    mb.obs.col(c) = buf.obs().col(k).cast<double>();
    mb.actions.col(c) = buf.actions().col(k).cast<double>();
    mb.ratio_logp.push_back(buf.log_probs()(0, k));
    mb.adv.push_back(buf.advantages()(0, k));
    mb.ret.push_back(buf.returns()(0, k));
    mb.old_v.push_back(buf.values()(0, k));
  }
  return mb;
}

// The PPO minibatch loss written out in double from the formulas of ppo.h (CleanRL's).
struct RefLoss {
  const PPO& ppo;
  const Minibatch& mb;
  double operator()(const std::vector<double>& actor_theta,
                    const std::vector<double>& log_std,
                    const std::vector<double>& critic_theta) const {
    const PPOOptions& o = ppo.options();
    const auto m = static_cast<std::size_t>(mb.obs.cols());
    const MatrixXd out = RefForward(ppo.actor(), actor_theta, mb.obs);
    const MatrixXd v = RefForward(ppo.critic(), critic_theta, mb.obs);
    std::vector<double> logp(m), ent(m);
    for (std::size_t i = 0; i < m; ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      if (ppo.kind() == PolicyKind::kDiagGaussian) {
        double lp = 0.0, h = 0.0;
        for (Eigen::Index j = 0; j < out.rows(); ++j) {
          const double sigma = std::exp(log_std[j]);
          const double z = (mb.actions(j, c) - out(j, c)) / sigma;
          lp += std::log(std::exp(-0.5 * z * z) / (sigma * std::sqrt(2 * std::numbers::pi)));
          h += 0.5 * std::log(2 * std::numbers::pi * std::numbers::e * sigma * sigma);
        }
        logp[i] = lp;
        ent[i] = h;
      } else {
        const Eigen::VectorXd ex = out.col(c).array().exp();
        const Eigen::VectorXd p = ex / ex.sum();
        logp[i] = std::log(p[static_cast<Eigen::Index>(mb.actions(0, c))]);
        ent[i] = -(p.array() * p.array().log()).sum();
      }
    }
    double mean = 0.0, ss = 0.0;
    for (double a : mb.adv) mean += a;
    mean /= m;
    for (double a : mb.adv) ss += (a - mean) * (a - mean);
    const double std = std::sqrt(ss / (m - 1));
    const double eps = o.clip_coef;
    double pg = 0.0, vl = 0.0, h = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      const double a = o.norm_adv ? (mb.adv[i] - mean) / (std + 1e-8) : mb.adv[i];
      const double ratio = std::exp(logp[i] - mb.ratio_logp[i]);
      pg += std::max(-a * ratio, -a * std::clamp(ratio, 1 - eps, 1 + eps));
      const double vi = v(0, static_cast<Eigen::Index>(i));
      const double un = (vi - mb.ret[i]) * (vi - mb.ret[i]);
      const double vc = mb.old_v[i] + std::clamp(vi - mb.old_v[i], -eps, eps);
      vl += o.clip_vloss ? std::max(un, (vc - mb.ret[i]) * (vc - mb.ret[i])) : un;
      h += ent[i];
    }
    return pg / m - o.ent_coef * h / m + o.vf_coef * 0.5 * vl / m;
  }
};

// Moves the stored old log-probs and old values so that every ratio and every value difference
// lies clear of the clip's kinks (|ρ − (1 ± ε)| and ||V − V_old| − ε| at least 0.03), with some
// samples inside and some outside the clip range.
void KeepClearOfKinks(PPO& ppo, RolloutBuffer& buf, Rng& rng) {
  const Eigen::Index n = buf.size();
  MatrixXf logp(1, n), v(1, n);
  ppo.LogProb(buf.obs(), buf.actions(), logp);
  ppo.Value(buf.obs(), v);
  const double eps = ppo.options().clip_coef;
  for (Eigen::Index k = 0; k < n; ++k) {
    double rho;
    do rho = rng.Uniform(0.5, 1.6);
    while (std::abs(rho - (1 - eps)) < 0.03 || std::abs(rho - (1 + eps)) < 0.03);
    buf.mutable_log_probs()(0, k) = logp(0, k) - static_cast<float>(std::log(rho));
    double dv;
    do dv = rng.Uniform(-0.5, 0.5);
    while (std::abs(std::abs(dv) - eps) < 0.03);
    buf.mutable_values()(0, k) = v(0, k) - static_cast<float>(dv);
  }
}

void ExpectGradientMatchesCentralDifferences(PolicyKind kind, int action_dim) {
  Rng init(21), rng(22);
  PPO ppo(3, action_dim, kind, TinyOptions(), init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  FillRollout(ppo, buf, rng);
  KeepClearOfKinks(ppo, buf, rng);
  buf.ComputeAdvantages(ppo.options().gamma, ppo.options().gae_lambda);
  const std::vector<int> idx = {3, 0, 9, 14, 5, 11, 7, 2};
  const PPOMinibatchLoss loss = ppo.ComputeMinibatchGradient(buf, idx);

  const Minibatch mb = Gather(buf, idx);
  const RefLoss ref{ppo, mb};
  const std::vector<double> th = ToDouble(ppo.actor().params()), ls = ToDouble(ppo.log_std()),
                            ph = ToDouble(ppo.critic().params());
  // The loss itself first (the ratios and value differences were moved clear of the clip's kinks).
  EXPECT_NEAR(loss.loss, ref(th, ls, ph), 1e-4 * (1 + std::abs(loss.loss)));
  const double h = 1e-6;
  auto check = [&](std::vector<double> base, const Eigen::Ref<const Eigen::VectorXf>& analytic,
                   int which, const char* what) {
    for (std::size_t p = 0; p < base.size(); ++p) {
      std::vector<double> plus = base, minus = base;
      plus[p] += h;
      minus[p] -= h;
      auto eval = [&](const std::vector<double>& x) {
        return which == 0 ? ref(x, ls, ph) : which == 1 ? ref(th, x, ph) : ref(th, ls, x);
      };
      const double fd = (eval(plus) - eval(minus)) / (2 * h);
      EXPECT_NEAR(analytic[static_cast<Eigen::Index>(p)], fd, 1e-4 + 2e-3 * std::abs(fd))
          << what << "[" << p << "]";
    }
  };
  check(th, ppo.actor().grads(), 0, "actor");
  check(ls, ppo.log_std_grad(), 1, "log_std");
  check(ph, ppo.critic().grads(), 2, "critic");
  // The gradient is not trivially zero.
  EXPECT_GT(ppo.actor().grads().norm(), 1e-3);
  EXPECT_GT(ppo.critic().grads().norm(), 1e-3);
}

TEST(PPO, GaussianMinibatchGradientMatchesCentralDifferences) {
  ExpectGradientMatchesCentralDifferences(PolicyKind::kDiagGaussian, 2);
}

TEST(PPO, CategoricalMinibatchGradientMatchesCentralDifferences) {
  ExpectGradientMatchesCentralDifferences(PolicyKind::kCategorical, 3);
}

TEST(PPO, ClippedRatioOnTheSideOfTheAdvantageGivesZeroPolicyGradient) {
  PPOOptions o = TinyOptions();
  o.norm_adv = false;
  o.ent_coef = 0.0;
  Rng init(5), rng(6);
  PPO ppo(3, 2, PolicyKind::kDiagGaussian, o, init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  FillRollout(ppo, buf, rng);
  const Eigen::Index n = buf.size();
  MatrixXf logp(1, n);
  ppo.LogProb(buf.obs(), buf.actions(), logp);
  std::vector<int> idx(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) idx[static_cast<std::size_t>(k)] = static_cast<int>(k);
  // A > 0 with ρ = 1.5 > 1 + ε, A < 0 with ρ = 0.5 < 1 − ε: the surrogate is flat in θ.
  for (Eigen::Index k = 0; k < n; ++k) {
    const bool positive = k % 2 == 0;
    buf.mutable_advantages()(0, k) = positive ? 1.0f + k : -1.0f - k;
    buf.mutable_log_probs()(0, k) = logp(0, k) - std::log(positive ? 1.5f : 0.5f);
  }
  const PPOMinibatchLoss clipped = ppo.ComputeMinibatchGradient(buf, idx);
  EXPECT_EQ(clipped.clipfrac, 1.0);
  EXPECT_EQ(ppo.actor().grads().cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(ppo.log_std_grad().cwiseAbs().maxCoeff(), 0.0f);
  // The other side of the clip (A > 0 with ρ < 1 − ε, A < 0 with ρ > 1 + ε) keeps its gradient.
  for (Eigen::Index k = 0; k < n; ++k)
    buf.mutable_log_probs()(0, k) = logp(0, k) - std::log(k % 2 == 0 ? 0.5f : 1.5f);
  ppo.ComputeMinibatchGradient(buf, idx);
  EXPECT_GT(ppo.actor().grads().cwiseAbs().maxCoeff(), 1e-4f);
}

// Does nothing: the ratio keeps the old log-probs, no penalty.
class NoOpAnchor : public PolicyAnchor {
 public:
  void Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) override {
    ++calls;
    EXPECT_EQ(in.states.cols(), out.ratio_log_probs.cols());
    EXPECT_EQ(out.ratio_log_probs, in.old_log_probs);
    out.ratio_log_probs = in.old_log_probs;  // writes the same values back
  }
  int calls = 0;
};

// ℓ_i = log π_old(a_i|s_i) − 0.1 s_i[0].
class ShiftingAnchor : public PolicyAnchor {
 public:
  void Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) override {
    for (Eigen::Index i = 0; i < in.states.cols(); ++i)
      out.ratio_log_probs(0, i) = in.old_log_probs(0, i) - 0.1f * in.states(0, i);
  }
};

bool SameBits(const PPO& a, const PPO& b) {
  return a.actor().params() == b.actor().params() && a.critic().params() == b.critic().params() &&
         a.log_std() == b.log_std();
}

TEST(PPO, NoOpAnchorIsBitIdenticalToNoAnchor) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    Rng i1(7), i2(7), r1(8), r2(8);
    PPO a(3, 2, kind, TinyOptions(), i1), b(3, 2, kind, TinyOptions(), i2);
    RolloutBuffer ba = a.MakeRolloutBuffer(), bb = b.MakeRolloutBuffer();
    NoOpAnchor anchor;
    for (int u = 0; u < 2; ++u) {
      FillRollout(a, ba, r1);
      FillRollout(b, bb, r2);
      const PPOUpdateStats sa = a.Update(ba, r1);
      const PPOUpdateStats sb = b.Update(bb, r2, &anchor);
      EXPECT_EQ(sa.policy_loss, sb.policy_loss);
      EXPECT_EQ(sa.approx_kl, sb.approx_kl);
    }
    EXPECT_EQ(anchor.calls, 2 * 2 * 2);  // updates × epochs × minibatches
    EXPECT_TRUE(SameBits(a, b)) << "kind " << static_cast<int>(kind);
  }
}

TEST(PPO, RatioAnchorIsTheSameAsReplacingTheStoredLogProbs) {
  Rng i1(9), i2(9), r1(10), r2(10);
  PPO a(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i1);
  PPO b(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i2);
  RolloutBuffer ba = a.MakeRolloutBuffer(), bb = b.MakeRolloutBuffer();
  FillRollout(a, ba, r1);
  FillRollout(b, bb, r2);
  for (Eigen::Index k = 0; k < bb.size(); ++k)
    bb.mutable_log_probs()(0, k) = bb.log_probs()(0, k) - 0.1f * bb.obs()(0, k);
  ShiftingAnchor anchor;
  const PPOUpdateStats sa = a.Update(ba, r1, &anchor);
  const PPOUpdateStats sb = b.Update(bb, r2);
  EXPECT_EQ(sa.approx_kl, sb.approx_kl);
  EXPECT_TRUE(SameBits(a, b));
  // and it is not a no-op
  Rng i3(9), r3(10);
  PPO c(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i3);
  RolloutBuffer bc = c.MakeRolloutBuffer();
  FillRollout(c, bc, r3);
  c.Update(bc, r3);
  EXPECT_FALSE(SameBits(a, c));
}

// P = c/B Σ_i Σ_j (μ_ji − t_j)² + c Σ_j (ℓ_j − u)² (Gaussian), or c/B Σ_i Σ_k z_ki² (categorical).
class PenaltyAnchor : public PolicyAnchor {
 public:
  static constexpr double kC = 0.7, kT = 0.3, kU = -0.2;
  void Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) override {
    out.penalty_active = true;
    const double b = static_cast<double>(in.states.cols());
    double p = 0.0;
    if (in.kind == PolicyKind::kDiagGaussian) {
      for (Eigen::Index i = 0; i < in.mean.cols(); ++i)
        for (Eigen::Index j = 0; j < in.mean.rows(); ++j) {
          const double d = in.mean(j, i) - kT;
          p += kC / b * d * d;
          out.grad_mean(j, i) += static_cast<float>(2 * kC / b * d);
        }
      for (Eigen::Index j = 0; j < in.log_std.rows(); ++j) {
        const double d = in.log_std(j, 0) - kU;
        p += kC * d * d;
        out.grad_log_std(j, 0) += static_cast<float>(2 * kC * d);
      }
    } else {
      for (Eigen::Index k = 0; k < in.logits.size(); ++k) {
        const double z = in.logits.data()[k];
        p += kC / b * z * z;
        out.grad_logits.data()[k] += static_cast<float>(2 * kC / b * z);
      }
    }
    out.penalty = p;
  }
};

TEST(PPO, PenaltyGradientReachesTheActorParameters) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    Rng init(31), rng(32);
    PPO ppo(3, 2, kind, TinyOptions(), init);
    RolloutBuffer buf = ppo.MakeRolloutBuffer();
    FillRollout(ppo, buf, rng);
    KeepClearOfKinks(ppo, buf, rng);
    buf.ComputeAdvantages(0.99, 0.95);
    const std::vector<int> idx = {1, 4, 6, 8, 10, 12, 13, 15};
    const PPOMinibatchLoss plain = ppo.ComputeMinibatchGradient(buf, idx);
    const Eigen::VectorXf g_plain = ppo.actor().grads(), ls_plain = ppo.log_std_grad();
    PenaltyAnchor anchor;
    const PPOMinibatchLoss with = ppo.ComputeMinibatchGradient(buf, idx, &anchor);
    const Eigen::VectorXf g_pen = ppo.actor().grads() - g_plain;
    const Eigen::VectorXf ls_pen = ppo.log_std_grad() - ls_plain;

    // P(θ, ℓ) in double through the reference forward.
    const Minibatch mb = Gather(buf, idx);
    auto penalty = [&](const std::vector<double>& th, const std::vector<double>& ls) {
      const MatrixXd out = RefForward(ppo.actor(), th, mb.obs);
      const double b = static_cast<double>(out.cols());
      double p = 0.0;
      if (kind == PolicyKind::kDiagGaussian) {
        p += PenaltyAnchor::kC / b * (out.array() - PenaltyAnchor::kT).square().sum();
        for (double l : ls)
          p += PenaltyAnchor::kC * (l - PenaltyAnchor::kU) * (l - PenaltyAnchor::kU);
      } else {
        p += PenaltyAnchor::kC / b * out.array().square().sum();
      }
      return p;
    };
    const std::vector<double> th = ToDouble(ppo.actor().params()), ls = ToDouble(ppo.log_std());
    EXPECT_NEAR(with.penalty, penalty(th, ls), 1e-5 * (1 + with.penalty));
    EXPECT_NEAR(with.loss - plain.loss, with.penalty, 1e-5 * (1 + std::abs(with.loss)));
    const double h = 1e-6;
    for (std::size_t p = 0; p < th.size(); ++p) {
      std::vector<double> plus = th, minus = th;
      plus[p] += h;
      minus[p] -= h;
      const double fd = (penalty(plus, ls) - penalty(minus, ls)) / (2 * h);
      EXPECT_NEAR(g_pen[static_cast<Eigen::Index>(p)], fd, 2e-4 + 2e-3 * std::abs(fd))
          << "θ[" << p << "] kind " << static_cast<int>(kind);
    }
    for (std::size_t j = 0; j < ls.size(); ++j) {
      std::vector<double> plus = ls, minus = ls;
      plus[j] += h;
      minus[j] -= h;
      const double fd = (penalty(th, plus) - penalty(th, minus)) / (2 * h);
      EXPECT_NEAR(ls_pen[static_cast<Eigen::Index>(j)], fd, 2e-4 + 2e-3 * std::abs(fd));
    }
    EXPECT_GT(g_pen.norm(), 1e-3);
  }
}

TEST(PPO, OneGlobalClipScalesActorLogStdAndCriticAlike) {
  PPOOptions o = TinyOptions();
  o.max_grad_norm = 1e-3;  // far below the gradient's norm
  Rng init(13), rng(14);
  PPO ppo(3, 2, PolicyKind::kDiagGaussian, o, init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  FillRollout(ppo, buf, rng);
  buf.ComputeAdvantages(o.gamma, o.gae_lambda);
  const std::vector<int> idx = {0, 1, 2, 3, 4, 5, 6, 7};
  ppo.ComputeMinibatchGradient(buf, idx);
  const Eigen::VectorXf ga = ppo.actor().grads(), gl = ppo.log_std_grad(),
                        gc = ppo.critic().grads();
  const double norm =
      std::sqrt(ga.squaredNorm() + static_cast<double>(gl.squaredNorm()) + gc.squaredNorm());
  const PPOMinibatchLoss l = ppo.MinibatchStep(buf, idx);
  EXPECT_NEAR(l.grad_norm, norm, 1e-6 * norm);
  const auto c = static_cast<float>(o.max_grad_norm / (l.grad_norm + 1e-6));
  ASSERT_LT(c, 1.0f);
  EXPECT_EQ(ppo.actor().grads(), (ga * c).eval());
  EXPECT_EQ(ppo.log_std_grad(), (gl * c).eval());
  EXPECT_EQ(ppo.critic().grads(), (gc * c).eval());
}

TEST(PPO, UpdateIsAdvantagesThenShuffledMinibatchSteps) {
  Rng i1(60), i2(60), r1(61);
  PPO a(3, 2, PolicyKind::kCategorical, TinyOptions(), i1);
  PPO b(3, 2, PolicyKind::kCategorical, TinyOptions(), i2);
  RolloutBuffer ba = a.MakeRolloutBuffer();
  FillRollout(a, ba, r1);
  RolloutBuffer bb = ba;
  Rng r2 = r1;
  a.Update(ba, r1);
  // The same by hand, as a loop resuming inside an update would run it.
  const PPOOptions& o = b.options();
  bb.ComputeAdvantages(o.gamma, o.gae_lambda);
  const auto m = static_cast<std::size_t>(o.minibatch_size());
  for (int epoch = 0; epoch < o.update_epochs; ++epoch) {
    bb.Shuffle(r2);
    for (int k = 0; k < o.num_minibatches; ++k)
      b.MinibatchStep(bb, std::span<const int>(bb.indices().data() + k * m, m), nullptr, epoch, k);
  }
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_TRUE(r1 == r2);
}

TEST(PPO, TargetKlStopsAfterTheEpochThatExceedsIt) {
  PPOOptions o = TinyOptions();
  o.update_epochs = 3;
  o.target_kl = 1e-12;  // any step exceeds it
  Rng init(1), rng(2);
  PPO ppo(3, 2, PolicyKind::kDiagGaussian, o, init);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  FillRollout(ppo, buf, rng);
  const PPOUpdateStats s = ppo.Update(buf, rng);
  EXPECT_TRUE(s.early_stopped);
  EXPECT_EQ(s.epochs, 1);
  EXPECT_EQ(s.minibatches, o.num_minibatches);  // CleanRL checks after the whole epoch
  o.target_kl.reset();
  Rng init2(1), rng2(2);
  PPO full(3, 2, PolicyKind::kDiagGaussian, o, init2);
  FillRollout(full, buf, rng2);
  const PPOUpdateStats f = full.Update(buf, rng2);
  EXPECT_FALSE(f.early_stopped);
  EXPECT_EQ(f.epochs, 3);
  EXPECT_EQ(f.minibatches, 3 * o.num_minibatches);
}

TEST(PPO, SameSeedsGiveTheSameBits) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    Rng i1(40), i2(40), r1(41), r2(41);
    PPO a(3, 2, kind, TinyOptions(), i1), b(3, 2, kind, TinyOptions(), i2);
    RolloutBuffer ba = a.MakeRolloutBuffer(), bb = b.MakeRolloutBuffer();
    const Eigen::VectorXf start = a.actor().params();
    for (int u = 0; u < 3; ++u) {
      FillRollout(a, ba, r1);
      FillRollout(b, bb, r2);
      a.Update(ba, r1);
      b.Update(bb, r2);
    }
    EXPECT_TRUE(SameBits(a, b));
    EXPECT_TRUE(r1 == r2);
    EXPECT_NE(a.actor().params(), start);  // it did learn something
  }
}

TEST(PPO, SaveLoadContinueMatchesAnUninterruptedRun) {
  Rng i1(50), i2(99), r1(51);
  PPO a(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i1);
  PPO b(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i2);  // another init, overwritten
  RolloutBuffer buf = a.MakeRolloutBuffer();
  FillRollout(a, buf, r1);
  a.Update(buf, r1);
  a.set_learning_rate(5e-3);
  std::stringstream s;
  a.Save(s);
  b.Load(s);
  std::stringstream s2;
  b.Save(s2);
  EXPECT_EQ(s.str(), s2.str());
  EXPECT_EQ(b.num_updates(), 1);
  EXPECT_EQ(b.learning_rate(), 5e-3);
  Rng r2 = r1;
  RolloutBuffer buf2 = buf;
  FillRollout(a, buf, r1);
  FillRollout(b, buf2, r2);
  a.Update(buf, r1);
  b.Update(buf2, r2);
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_EQ(a.actor_optimizer().exp_avg_sq(), b.actor_optimizer().exp_avg_sq());
}

TEST(PPO, LoadRefusesAnotherAgentAndChangesNothing) {
  Rng i1(1), i2(2);
  PPO a(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), i1);
  PPO cat(3, 2, PolicyKind::kCategorical, TinyOptions(), i2);
  PPOOptions wide = TinyOptions();
  wide.actor_hidden = {5};
  PPO other(3, 2, PolicyKind::kDiagGaussian, wide, i2);
  std::stringstream s;
  a.Save(s);
  const Eigen::VectorXf before = cat.actor().params();
  try {
    cat.Load(s);
    ADD_FAILURE() << "a categorical agent loaded a Gaussian one";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("ppo.kind"), std::string::npos) << e.what();
  }
  EXPECT_EQ(cat.actor().params(), before);
  std::stringstream s2(s.str());
  const Eigen::VectorXf other_before = other.actor().params();
  EXPECT_THROW(other.Load(s2), InvalidArgument);
  EXPECT_EQ(other.actor().params(), other_before);
}

TEST(PPO, UpdateSampleAndValueDoNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    PPOOptions o = TinyOptions();
    o.target_kl = 10.0;
    Rng init(3), rng(4);
    PPO ppo(3, 2, kind, o, init);
    RolloutBuffer buf = ppo.MakeRolloutBuffer();
    FillRollout(ppo, buf, rng);
    NoOpAnchor anchor;
    ppo.Update(buf, rng, &anchor);  // warm-up
    MatrixXf obs = MatrixXf::Ones(3, o.num_envs), a(ppo.action_rows(), o.num_envs),
             lp(1, o.num_envs), v(1, o.num_envs);
    Eigen::VectorXd one_obs = Eigen::VectorXd::Ones(3), one_act(ppo.action_rows());
    const long n = mnemo::testing::CountAllocations([&] {
      ppo.Update(buf, rng, &anchor);
      ppo.Update(buf, rng);
      ppo.Sample(obs, rng, a, lp, v);
      ppo.Value(obs, v);
      ppo.Act(one_obs, one_act);
    });
    EXPECT_EQ(n, 0) << "kind " << static_cast<int>(kind);
  }
}

TEST(PPO, ActIsTheMeanOrTheArgmax) {
  Rng init(6);
  PPO g(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), init);
  Eigen::VectorXd obs(3);
  obs << 0.3, -1.0, 2.0;
  Eigen::VectorXd act(2);
  g.Act(obs, act);
  const MatrixXf mean = g.actor().Forward(obs.cast<float>());
  EXPECT_EQ(act.cast<float>(), mean.col(0));
  PPO c(3, 4, PolicyKind::kCategorical, TinyOptions(), init);
  Eigen::VectorXd idx(1);
  c.Act(obs, idx);
  const MatrixXf logits = c.actor().Forward(obs.cast<float>());
  Eigen::Index best;
  logits.col(0).maxCoeff(&best);
  EXPECT_EQ(idx[0], static_cast<double>(best));
}

TEST(PPO, PresetsAreValidAndAnnealingIsCleanRLs) {
  for (const PPOOptions& o : {PPOOptions::CleanRLContinuous(), PPOOptions::CleanRLDiscrete(),
                              PPOOptions::PaperDefaults(), PPOOptions::RLtoolsPendulum()})
    EXPECT_NO_THROW(o.Validate());
  const PPOOptions r = PPOOptions::RLtoolsPendulum();
  EXPECT_EQ(r.batch_size(), 4096);
  EXPECT_EQ(r.minibatch_size(), 256);
  EXPECT_EQ(r.total_timesteps / r.batch_size(), 75);
  EXPECT_EQ(PPOOptions::CleanRLContinuous().minibatch_size(), 64);
  EXPECT_EQ(AnnealedLearningRate(3e-4, 1, 10), 3e-4);
  EXPECT_NEAR(AnnealedLearningRate(3e-4, 10, 10), 3e-5, 1e-18);
  EXPECT_THROW(AnnealedLearningRate(3e-4, 11, 10), InvalidArgument);
  Rng init(1);
  PPO ppo(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), init);
  ppo.set_learning_rate(1e-5);
  EXPECT_EQ(ppo.actor_optimizer().options().learning_rate, 1e-5);
  EXPECT_EQ(ppo.log_std_optimizer().options().learning_rate, 1e-5);
  EXPECT_EQ(ppo.critic_optimizer().options().learning_rate, 1e-5);
}

TEST(PPO, BadOptionsAreRefusedNamingTheField) {
  auto message = [](const PPOOptions& o) {
    try {
      o.Validate();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  struct Case {
    const char* field;
    void (*mutate)(PPOOptions&);
  };
  const Case cases[] = {
      {"ppo.num_minibatches", [](PPOOptions& o) { o.num_minibatches = 3; }},     // 2048 % 3 != 0
      {"ppo.num_minibatches", [](PPOOptions& o) { o.num_minibatches = 2048; }},  // M = 1
      {"ppo.gamma", [](PPOOptions& o) { o.gamma = 1.5; }},
      {"ppo.gae_lambda", [](PPOOptions& o) { o.gae_lambda = -0.1; }},
      {"ppo.clip_coef", [](PPOOptions& o) { o.clip_coef = 0.0; }},
      {"ppo.target_kl", [](PPOOptions& o) { o.target_kl = -1.0; }},
      {"ppo.max_grad_norm", [](PPOOptions& o) { o.max_grad_norm = -0.5; }},
      {"ppo.actor_hidden", [](PPOOptions& o) { o.actor_hidden.clear(); }},
      {"ppo.critic_hidden[1]",
       [](PPOOptions& o) {
         o.critic_hidden = {4, 0};
       }},
      {"ppo.initial_std", [](PPOOptions& o) { o.initial_std = 0.0; }},
      {"ppo.update_epochs", [](PPOOptions& o) { o.update_epochs = 0; }},
      {"ppo.optimizer.learning_rate", [](PPOOptions& o) { o.optimizer.learning_rate = -1; }},
  };
  for (const Case& c : cases) {
    PPOOptions o;
    c.mutate(o);
    const std::string m = message(o);
    EXPECT_NE(m.find(c.field), std::string::npos) << c.field << ": " << m;
  }
  Rng rng(1);
  EXPECT_THROW(PPO(3, 1, PolicyKind::kCategorical, TinyOptions(), rng), InvalidArgument);
  EXPECT_THROW(PPO(0, 1, PolicyKind::kDiagGaussian, TinyOptions(), rng), InvalidArgument);
  PPO ppo(3, 2, PolicyKind::kDiagGaussian, TinyOptions(), rng);
  RolloutBuffer wrong(4, 2, 3, 2);
  EXPECT_THROW(ppo.Update(wrong, rng), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::agents
