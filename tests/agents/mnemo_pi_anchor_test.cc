// agents/mnemo/mnemo_pi: Mnemo-π as PPO's PolicyAnchor. Defining properties: with an empty memory,
// ρ = +∞ or an iteration off the period the Update is PPO's bit for bit; the default ratio form's
// denominators are eq. 15's closed-form alignment (derived by hand on a policy whose mean does not
// depend on the state) and move the mean toward the history when PPO alone would not move it; the
// KL penalty does the same; LITERAL eq. 17 gives the surrogate no policy gradient and its loss is
// the hand-computed surrogate of π_hist/π_θold; LITERAL Alg. 3 runs; Save/Load resumes exactly;
// the stats are the hand-computed distances; Apply does not allocate; bad options are refused
// naming the field.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "agents/mnemo/mnemo_pi.h"
#include "agents/ppo/ppo.h"
#include "agents/train/config.h"
#include "agents/train/mnemo_pi_config_keys.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::MatrixXf;
using Eigen::VectorXf;

constexpr int kAnchorObs = 3;

PPOOptions Tiny() {
  PPOOptions o;
  o.num_envs = 2;
  o.num_steps = 16;
  o.num_minibatches = 2;  // M = 16
  o.update_epochs = 2;
  o.actor_hidden = {4};
  o.critic_hidden = {4};
  o.ent_coef = 0.01;
  o.optimizer.learning_rate = 1e-2;
  o.initial_std = 0.8;
  o.actor_output_gain = 1.0;
  return o;
}

int ActionDim(PolicyKind kind) {
  return kind == PolicyKind::kDiagGaussian ? 2 : 3;
}

PPO MakePPO(PolicyKind kind, std::uint64_t seed = 1, PPOOptions o = Tiny()) {
  Rng init(seed);
  return PPO(kAnchorObs, ActionDim(kind), kind, o, init);
}

// A rollout of a made-up environment: random observations, the agent's own samples, a reward that
// depends on the action.
void FillRollout(PPO& ppo, RolloutBuffer& buf, Rng& rng) {
  const int n = buf.num_envs();
  MatrixXf obs(ppo.obs_dim(), n);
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
      buf.truncated(t)(0, e) = 0.0f;
    }
  }
  for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
  ppo.Value(obs, buf.last_values());
}

// Shifts the policy: the Gaussian mean's output bias, or the logits' (toward action 0).
void Shift(PPO& ppo, float by) {
  const int last = ppo.actor().num_layers() - 1;
  if (ppo.kind() == PolicyKind::kDiagGaussian) {
    ppo.actor().bias(last).array() += by;
  } else {
    ppo.actor().bias(last)(0) += 2.0f * by;
  }
}

// Fills the anchor's memory with the rollout states under a shifted copy of `ppo`.
void FillMemory(MnemoPi& anchor, PolicyKind kind, const RolloutBuffer& buf, float shift) {
  PPO hist = MakePPO(kind);
  Shift(hist, shift);
  anchor.PrepareRollout(hist, buf, 1);
  anchor.Store();
}

bool SameParams(const PPO& a, const PPO& b) {
  return a.actor().params() == b.actor().params() && a.critic().params() == b.critic().params() &&
         a.log_std() == b.log_std();
}

bool AllFinite(const PPO& p) {
  return p.actor().params().allFinite() && p.critic().params().allFinite() &&
         p.log_std().allFinite();
}

// Alg. 3's Gaussian fusion runs a Sinkhorn of n × n samples per rollout state: n = 8 keeps the
// tests fast (the default 64 costs tens of ms per state).
MnemoPiOptions FewSamples(MnemoPiOptions o) {
  o.sample_fusion.samples = 8;
  return o;
}

MnemoPiOptions AllStored(MnemoPiOptions o) {
  o.store_per_iteration = 0;
  return o;
}

// ---------------------------------------------------------------------------------------------

TEST(MnemoPiAnchor, EmptyMemoryGivesPlainPPOBitForBit) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical})
    for (const MnemoPiOptions& options : {MnemoPiOptions::Default(), MnemoPiOptions::LiteralEq17(),
                                          MnemoPiOptions::LiteralAlg3()}) {
      MnemoPiOptions o = options;
      o.store_before_retrieval = false;  // else the literal presets store first
      if (kind == PolicyKind::kCategorical) o.history = HistoryForm::kBarycenter;
      PPO a = MakePPO(kind), b = MakePPO(kind);
      RolloutBuffer buf = a.MakeRolloutBuffer();
      Rng fill(7);
      FillRollout(a, buf, fill);
      RolloutBuffer buf_b = buf;
      MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
      anchor.PrepareRollout(a, buf, 1);
      EXPECT_FALSE(anchor.active());
      EXPECT_FALSE(anchor.last_stats().active);
      Rng ra(11), rb(11);
      a.Update(buf, ra, &anchor);
      b.Update(buf_b, rb);
      EXPECT_TRUE(SameParams(a, b)) << ToString(o.form);
      anchor.Store();
      EXPECT_EQ(anchor.memory_size(), 32u);  // TN = 32 <= store_per_iteration
    }
}

TEST(MnemoPiAnchor, InfiniteRhoGivesPlainPPOBitForBit) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical})
    for (MnemoPiForm form : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty}) {
      MnemoPiOptions o = MnemoPiOptions::Default();
      o.form = form;
      o.alignment.rho = std::numeric_limits<double>::infinity();
      PPO a = MakePPO(kind), b = MakePPO(kind);
      RolloutBuffer buf = a.MakeRolloutBuffer();
      Rng fill(8);
      FillRollout(a, buf, fill);
      RolloutBuffer buf_b = buf;
      MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
      FillMemory(anchor, kind, buf, 1.0f);
      ASSERT_GT(anchor.memory_size(), 0u);
      anchor.PrepareRollout(a, buf, 2);
      EXPECT_FALSE(anchor.active());
      Rng ra(12), rb(12);
      a.Update(buf, ra, &anchor);
      b.Update(buf_b, rb);
      EXPECT_TRUE(SameParams(a, b)) << ToString(form);
    }
}

TEST(MnemoPiAnchor, FiniteRhoChangesTheUpdate) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical})
    for (MnemoPiForm form : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty}) {
      MnemoPiOptions o = MnemoPiOptions::Default();
      o.form = form;
      PPO a = MakePPO(kind), b = MakePPO(kind);
      RolloutBuffer buf = a.MakeRolloutBuffer();
      Rng fill(8);
      FillRollout(a, buf, fill);
      RolloutBuffer buf_b = buf;
      MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
      FillMemory(anchor, kind, buf, 1.0f);
      anchor.PrepareRollout(a, buf, 2);
      EXPECT_TRUE(anchor.active());
      Rng ra(12), rb(12);
      a.Update(buf, ra, &anchor);
      b.Update(buf_b, rb);
      EXPECT_FALSE(SameParams(a, b)) << ToString(form);
      EXPECT_TRUE(AllFinite(a));
    }
}

// A Gaussian policy whose mean does not depend on s (output weights 0): μ(s) = b, σ = e^ℓ. The
// history is the same policy with b + Δ (Δ = (δ, 0)), so π_hist = N(b + Δ, σ²) at every state, and
// eq. 15's closed form (eq15-closed-form.md A) gives m* = (2σ² (b + Δ) + ρ b)/(2σ² + ρ) and s* = (σ
// + √(σ² + (2 + ρ/σ²)ρ))/(2 + ρ/σ²) = σ (σ_h = σ makes the root (2σ + ρ/σ)/(2 + ρ/σ²)).
struct ConstantMeanCase {
  PolicyKind kind = PolicyKind::kDiagGaussian;
  PPO ppo = MakePPO(PolicyKind::kDiagGaussian);
  PPO hist = MakePPO(PolicyKind::kDiagGaussian);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  float delta = 0.6f;

  ConstantMeanCase() {
    const int last = ppo.actor().num_layers() - 1;
    for (PPO* p : {&ppo, &hist}) {
      p->actor().weight(last).setZero();
      p->actor().bias(last) << 0.2f, -0.3f;
    }
    hist.actor().bias(last)(0) += delta;  // Δ along dimension 0 only
    // Pairs of columns (2i, 2i + 1) share the state and the action, with advantages +1 and −1:
    // PPO's policy gradient at θ_old is zero for the mean, so any move of it is the anchor's.
    Rng rng(21);
    const Eigen::Index tn = buf.size();
    MatrixXf obs(kAnchorObs, 1), a(2, 1), lp(1, 1), v(1, 1);
    for (Eigen::Index c = 0; c < tn; c += 2) {
      for (int k = 0; k < kAnchorObs; ++k) obs(k, 0) = static_cast<float>(rng.Normal());
      ppo.Sample(obs, rng, a, lp, v);
      for (Eigen::Index d : {c, c + 1}) {
        buf.mutable_obs().col(d) = obs.col(0);
        buf.mutable_actions().col(d) = a.col(0);
        buf.mutable_log_probs()(0, d) = lp(0, 0);
        buf.mutable_values()(0, d) = 0.0f;
        buf.mutable_returns()(0, d) = 0.0f;
      }
      buf.mutable_advantages()(0, c) = 1.0f;
      buf.mutable_advantages()(0, c + 1) = -1.0f;
    }
  }
  std::vector<int> AllColumns() const {
    std::vector<int> idx(static_cast<std::size_t>(buf.size()));
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
    return idx;
  }
  // −∂L/∂b (the output bias, i.e. the direction the mean moves) after one minibatch gradient.
  VectorXf MeanDirection(PolicyAnchor* anchor) {
    const std::vector<int> idx = AllColumns();
    ppo.ComputeMinibatchGradient(buf, idx, anchor);
    const int last = ppo.actor().num_layers() - 1;
    return -ppo.actor().bias_grad(last);
  }
};

TEST(MnemoPiAnchor, RatioDenominatorsAreTheClosedFormAlignment) {
  ConstantMeanCase c;
  MnemoPiOptions o = AllStored(MnemoPiOptions::Default());
  MnemoPi anchor(c.kind, kAnchorObs, 2, o);
  anchor.PrepareRollout(c.hist, c.buf, 1);
  anchor.Store();
  anchor.PrepareRollout(c.ppo, c.buf, 2);
  ASSERT_TRUE(anchor.active());
  const double rho = o.alignment.rho;
  const Eigen::VectorXf sigma = c.ppo.log_std().array().exp();
  const int last = c.ppo.actor().num_layers() - 1;
  double w2_sq = 0.0, kl = 0.0;
  std::vector<double> m_star(2);
  for (int k = 0; k < 2; ++k) {
    const double s2 = double{sigma(k)} * sigma(k);
    const double b = c.ppo.actor().bias(last)(k), bh = c.hist.actor().bias(last)(k);
    m_star[k] = (2.0 * s2 * bh + rho * b) / (2.0 * s2 + rho);
    w2_sq += (m_star[k] - b) * (m_star[k] - b);
    kl += (m_star[k] - b) * (m_star[k] - b) / (2.0 * s2);
  }
  for (Eigen::Index j = 0; j < c.buf.size(); ++j) {
    double expected = 0.0;
    for (int k = 0; k < 2; ++k) {
      const double z = (c.buf.actions()(k, j) - m_star[k]) / sigma(k);
      expected +=
          -0.5 * z * z - std::log(double{sigma(k)}) - 0.5 * std::log(2.0 * std::numbers::pi);
    }
    EXPECT_NEAR(anchor.prepared_log_probs()(0, j), expected, 2e-5 * (1.0 + std::abs(expected)))
        << "column " << j;
  }
  // The stats: W₂ = ‖m* − b‖ (equal σ), both KLs = Σ (m* − b)²/(2σ²), entropy that of N(·, σ²).
  const MnemoPiStats& s = anchor.last_stats();
  EXPECT_TRUE(s.active);
  EXPECT_EQ(s.iteration, 2);
  EXPECT_EQ(s.memory_size, static_cast<double>(c.buf.size()));
  EXPECT_NEAR(s.w2, std::sqrt(w2_sq), 1e-5);
  EXPECT_NEAR(s.kl_align_old, kl, 1e-5);
  EXPECT_NEAR(s.kl_old_align, kl, 1e-5);
  EXPECT_NEAR(s.anchor_entropy, s.policy_entropy, 1e-5);
  // The stored states are the rollout's own: the nearest neighbour is at distance 0.
  EXPECT_NEAR(s.nearest_distance, 0.0, 1e-6);
  EXPECT_GE(s.retrieval_distance, 0.0);
  EXPECT_GT(s.anchor_log_ratio, 0.0);
  EXPECT_EQ(s.failures, 0);
}

TEST(MnemoPiAnchor, DefaultMovesTheMeanTowardTheHistory) {
  for (MnemoPiForm form : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty}) {
    ConstantMeanCase c;
    const VectorXf plain = c.MeanDirection(nullptr);
    MnemoPiOptions o = AllStored(MnemoPiOptions::Default());
    o.form = form;
    MnemoPi anchor(c.kind, kAnchorObs, 2, o);
    anchor.PrepareRollout(c.hist, c.buf, 1);
    anchor.Store();
    anchor.PrepareRollout(c.ppo, c.buf, 2);
    ASSERT_TRUE(anchor.active());
    const VectorXf anchored = c.MeanDirection(&anchor);
    // With Δ along dimension 0, the ratio at θ_old is r(a) = π_θold(a)/π^align(a), a function of
    // a_0 alone, decreasing in a_0. A pair (±1 advantages) acts only outside the clip band: where
    // r < 1 − ε (a_0 far on the history's side) the +1 sample raises π(a), where r > 1 + ε (a_0
    // below μ_0) the −1 sample lowers it; both move μ_0 toward b_0 + δ. So every active column
    // pushes dimension 0 the same way, and PPO alone (pairs cancel) does not move it at all.
    EXPECT_NEAR(plain(0), 0.0f, 1e-6f) << "PPO alone should not move the mean here";
    EXPECT_NEAR(plain(1), 0.0f, 1e-6f);
    EXPECT_GT(anchored(0), 1e-3f) << ToString(form) << ": toward b_0 + δ";
    if (form == MnemoPiForm::kAlignKLPenalty) {
      EXPECT_NEAR(anchored(1), 0.0f, 1e-6f);
    }
    // And a history on the other side pulls the other way.
    ConstantMeanCase d;
    d.hist.actor().bias(d.hist.actor().num_layers() - 1)(0) -= 2.0f * d.delta;
    MnemoPi other(d.kind, kAnchorObs, 2, o);
    other.PrepareRollout(d.hist, d.buf, 1);
    other.Store();
    other.PrepareRollout(d.ppo, d.buf, 2);
    const VectorXf away = d.MeanDirection(&other);
    EXPECT_LT(away(0), -1e-3f) << ToString(form);
  }
}

TEST(MnemoPiAnchor, PenaltyGradientIsTheKlGradient) {
  // P = c · mean KL(π_θ ‖ π^align); with m* and σ* = σ: ∂P/∂μ = c (μ − m*)/σ² per column, so
  // the bias gradient difference to plain PPO is c (b − m*)/σ² (summed over columns / M).
  ConstantMeanCase c;
  const VectorXf plain = c.MeanDirection(nullptr);
  MnemoPiOptions o = AllStored(MnemoPiOptions::Default());
  o.form = MnemoPiForm::kAlignKLPenalty;
  o.penalty_coef = 0.5;
  MnemoPi anchor(c.kind, kAnchorObs, 2, o);
  anchor.PrepareRollout(c.hist, c.buf, 1);
  anchor.Store();
  anchor.PrepareRollout(c.ppo, c.buf, 2);
  const VectorXf anchored = c.MeanDirection(&anchor);
  const int last = c.ppo.actor().num_layers() - 1;
  const double rho = o.alignment.rho;
  for (int k = 0; k < 2; ++k) {
    const double s2 = std::exp(2.0 * c.ppo.log_std()(k));
    const double b = c.ppo.actor().bias(last)(k), bh = c.hist.actor().bias(last)(k);
    const double m_star = (2.0 * s2 * bh + rho * b) / (2.0 * s2 + rho);
    EXPECT_NEAR(anchored(k) - plain(k), o.penalty_coef * (m_star - b) / s2, 1e-5) << k;
  }
}

TEST(MnemoPiAnchor, LiteralEq17HasNoPolicyGradient) {
  // Gaussian: the surrogate's gradient is zero, so the mean network's gradient is exactly zero
  // and ℓ's is the entropy term's −c_ent; the critic's is PPO's. The reported policy loss is the
  // surrogate of r = π_hist/π_θold, computed here from the densities by hand.
  ConstantMeanCase c;
  MnemoPiOptions o = AllStored(MnemoPiOptions::LiteralEq17());
  o.store_before_retrieval = false;  // π_hist = the shifted policy alone (hand-computable)
  MnemoPi anchor(c.kind, kAnchorObs, 2, o);
  anchor.PrepareRollout(c.hist, c.buf, 1);
  anchor.Store();
  anchor.PrepareRollout(c.ppo, c.buf, 2);
  ASSERT_TRUE(anchor.active());
  const std::vector<int> idx = c.AllColumns();
  const PPOMinibatchLoss plain = c.ppo.ComputeMinibatchGradient(c.buf, idx, nullptr);
  const VectorXf critic_plain = c.ppo.critic().grads();
  const PPOMinibatchLoss lit = c.ppo.ComputeMinibatchGradient(c.buf, idx, &anchor);
  EXPECT_TRUE((c.ppo.actor().grads().array() == 0.0f).all());
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(c.ppo.log_std_grad()(k), -c.ppo.options().ent_coef, 1e-6);
  EXPECT_EQ(c.ppo.critic().grads(), critic_plain);
  EXPECT_EQ(lit.value_loss, plain.value_loss);
  // The surrogate by hand: π_hist = N(b + Δ, σ²) (every item the same Gaussian).
  const int last = c.ppo.actor().num_layers() - 1;
  double sum = 0.0;
  const double eps = c.ppo.options().clip_coef;
  // Advantages ±1 normalised: mean 0, std (n − 1 denominator) = √(n/(n − 1)).
  const double n = static_cast<double>(idx.size());
  const double adv_scale = std::sqrt(n / (n - 1.0)) + 1e-8;
  for (int j : idx) {
    double log_r = 0.0;
    for (int k = 0; k < 2; ++k) {
      const double s = std::exp(double{c.ppo.log_std()(k)});
      const double a = c.buf.actions()(k, j);
      const double zh = (a - c.hist.actor().bias(last)(k)) / s;
      const double zo = (a - c.ppo.actor().bias(last)(k)) / s;
      log_r += -0.5 * zh * zh + 0.5 * zo * zo;
    }
    const double r = std::exp(log_r);
    const double adv = c.buf.advantages()(0, j) / adv_scale;
    sum += std::max(-adv * r, -adv * std::clamp(r, 1.0 - eps, 1.0 + eps));
  }
  EXPECT_NEAR(lit.policy_loss, sum / n, 1e-4 * (1.0 + std::abs(sum / n)));
  EXPECT_NE(lit.policy_loss, plain.policy_loss);

  // Categorical, no entropy bonus: no actor gradient at all.
  PPOOptions po = Tiny();
  po.ent_coef = 0.0;
  PPO cat = MakePPO(PolicyKind::kCategorical, 1, po);
  RolloutBuffer buf = cat.MakeRolloutBuffer();
  Rng fill(9);
  FillRollout(cat, buf, fill);
  buf.ComputeAdvantages(po.gamma, po.gae_lambda);
  MnemoPiOptions oc = MnemoPiOptions::LiteralEq17();
  oc.history = HistoryForm::kBarycenter;
  MnemoPi cat_anchor(PolicyKind::kCategorical, kAnchorObs, 3, oc);
  FillMemory(cat_anchor, PolicyKind::kCategorical, buf, 1.0f);
  cat_anchor.PrepareRollout(cat, buf, 2);
  ASSERT_TRUE(cat_anchor.active());
  const PPOMinibatchLoss cl = cat.ComputeMinibatchGradient(buf, c.AllColumns(), &cat_anchor);
  EXPECT_TRUE((cat.actor().grads().array() == 0.0f).all());
  EXPECT_TRUE(std::isfinite(cl.policy_loss));
}

TEST(MnemoPiAnchor, LiteralFormsRun) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical})
    for (const MnemoPiOptions& preset :
         {MnemoPiOptions::LiteralEq17(), MnemoPiOptions::LiteralAlg3()}) {
      MnemoPiOptions o = FewSamples(preset);
      if (kind == PolicyKind::kCategorical) o.history = HistoryForm::kBarycenter;
      PPO ppo = MakePPO(kind);
      RolloutBuffer buf = ppo.MakeRolloutBuffer();
      MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
      Rng rng(5);
      bool was_active = false;
      for (std::int64_t it = 1; it <= 3; ++it) {
        FillRollout(ppo, buf, rng);
        anchor.PrepareRollout(ppo, buf, it);
        was_active = was_active || anchor.active();
        ppo.Update(buf, rng, &anchor);
        anchor.Store();
        EXPECT_TRUE(AllFinite(ppo)) << ToString(o.form) << " iteration " << it;
      }
      // Alg. 3's order stores before retrieving: even iteration 1 is coupled.
      EXPECT_TRUE(was_active) << ToString(o.form);
      EXPECT_TRUE(anchor.last_stats().active);
      EXPECT_GT(anchor.memory_size(), 0u);
    }
}

TEST(MnemoPiAnchor, PeriodSkipsTheCouplingOnOtherIterations) {
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical}) {
    MnemoPiOptions o = MnemoPiOptions::Default();
    o.period = 2;
    PPO a = MakePPO(kind), b = MakePPO(kind);
    RolloutBuffer buf = a.MakeRolloutBuffer();
    Rng fill(8);
    FillRollout(a, buf, fill);
    MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
    FillMemory(anchor, kind, buf, 1.0f);
    for (std::int64_t it : {3, 4}) {
      PPO x = a, y = b;
      RolloutBuffer bx = buf, by = buf;
      anchor.PrepareRollout(x, bx, it);
      EXPECT_EQ(anchor.active(), it % 2 == 0);
      Rng rx(3), ry(3);
      x.Update(bx, rx, &anchor);
      y.Update(by, ry);
      EXPECT_EQ(SameParams(x, y), it % 2 != 0) << "iteration " << it;
    }
  }
}

TEST(MnemoPiAnchor, StoresEvenlySpacedColumns) {
  MnemoPiOptions o = MnemoPiOptions::Default();
  o.store_per_iteration = 5;
  PPO ppo = MakePPO(PolicyKind::kDiagGaussian);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();  // TN = 32
  Rng fill(2);
  FillRollout(ppo, buf, fill);
  MnemoPi anchor(PolicyKind::kDiagGaussian, kAnchorObs, 2, o);
  anchor.PrepareRollout(ppo, buf, 1);
  anchor.Store();
  anchor.Store();  // once per PrepareRollout
  ASSERT_EQ(anchor.memory_size(), 5u);
  const MatrixXf mean = ppo.actor().Forward(buf.obs());
  for (std::size_t i = 0; i < 5; ++i) {
    const Eigen::Index col = static_cast<Eigen::Index>(i * 32 / 5);  // 0, 6, 12, 19, 25
    EXPECT_EQ(anchor.memory().State(i), buf.obs().col(col)) << i;
    EXPECT_EQ(anchor.memory().Mean(i), mean.col(col)) << i;
    EXPECT_EQ(anchor.memory().Std(i), VectorXf(ppo.log_std().array().exp())) << i;
  }
}

TEST(MnemoPiAnchor, SaveLoadResumesExactly) {
  struct Case {
    PolicyKind kind;
    MnemoPiOptions options;
  };
  MnemoPiOptions reservoir = MnemoPiOptions::Default();
  reservoir.memory.capacity = 40;
  reservoir.memory.eviction = Eviction::kReservoir;
  reservoir.memory.seed = 5;
  MnemoPiOptions penalty = MnemoPiOptions::Default();
  penalty.form = MnemoPiForm::kAlignKLPenalty;
  MnemoPiOptions alg3_cat = MnemoPiOptions::LiteralAlg3();
  for (const Case& k :
       {Case{PolicyKind::kDiagGaussian, reservoir},
        Case{PolicyKind::kDiagGaussian, FewSamples(MnemoPiOptions::LiteralAlg3())},
        Case{PolicyKind::kCategorical, penalty}, Case{PolicyKind::kCategorical, alg3_cat}}) {
    const int act = ActionDim(k.kind);
    PPO a = MakePPO(k.kind);
    RolloutBuffer buf = a.MakeRolloutBuffer();
    MnemoPi anchor(k.kind, kAnchorObs, act, k.options);
    Rng rng(31);
    for (std::int64_t it = 1; it <= 2; ++it) {
      FillRollout(a, buf, rng);
      anchor.PrepareRollout(a, buf, it);
      a.Update(buf, rng, &anchor);
      anchor.Store();
    }
    FillRollout(a, buf, rng);
    anchor.PrepareRollout(a, buf, 3);  // saved between PrepareRollout and Update
    ASSERT_TRUE(anchor.active());
    std::stringstream saved, saved_ppo;
    anchor.Save(saved);
    a.Save(saved_ppo);
    MnemoPi resumed(k.kind, kAnchorObs, act, k.options);
    resumed.Load(saved);
    PPO b = MakePPO(k.kind, 99);
    b.Load(saved_ppo);
    std::stringstream again;
    resumed.Save(again);
    EXPECT_EQ(again.str(), saved.str());
    EXPECT_EQ(resumed.last_stats().w2, anchor.last_stats().w2);
    RolloutBuffer buf_b = buf;
    Rng rng_b = rng;
    for (std::int64_t it = 3; it <= 4; ++it) {
      if (it == 4) {
        FillRollout(a, buf, rng);
        FillRollout(b, buf_b, rng_b);
        anchor.PrepareRollout(a, buf, it);
        resumed.PrepareRollout(b, buf_b, it);
      }
      a.Update(buf, rng, &anchor);
      b.Update(buf_b, rng_b, &resumed);
      anchor.Store();
      resumed.Store();
      EXPECT_TRUE(SameParams(a, b)) << ToString(k.options.form) << " iteration " << it;
    }
    std::stringstream end_a, end_b;
    anchor.Save(end_a);
    resumed.Save(end_b);
    EXPECT_EQ(end_a.str(), end_b.str());
  }
}

TEST(MnemoPiAnchor, LoadChecksShapesAndChangesNothingOnError) {
  PPO ppo = MakePPO(PolicyKind::kDiagGaussian);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  Rng rng(3);
  FillRollout(ppo, buf, rng);
  MnemoPi anchor(PolicyKind::kDiagGaussian, kAnchorObs, 2, MnemoPiOptions::Default());
  anchor.PrepareRollout(ppo, buf, 1);
  anchor.Store();
  std::stringstream saved;
  anchor.Save(saved);

  MnemoPi other(PolicyKind::kDiagGaussian, kAnchorObs + 1, 2, MnemoPiOptions::Default());
  std::stringstream before;
  other.Save(before);
  try {
    std::stringstream in(saved.str());
    other.Load(in);
    ADD_FAILURE() << "Load accepted another obs_dim";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("mnemo_pi.obs_dim"), std::string::npos) << e.what();
  }
  // A truncated stream: nothing changes either.
  MnemoPi same(PolicyKind::kDiagGaussian, kAnchorObs, 2, MnemoPiOptions::Default());
  std::stringstream same_before;
  same.Save(same_before);
  std::stringstream cut(saved.str().substr(0, saved.str().size() - 20));
  EXPECT_THROW(same.Load(cut), InvalidArgument);
  std::stringstream after, same_after;
  other.Save(after);
  same.Save(same_after);
  EXPECT_EQ(after.str(), before.str());
  EXPECT_EQ(same_after.str(), same_before.str());
  EXPECT_EQ(same.memory_size(), 0u);
}

TEST(MnemoPiAnchor, ApplyDoesNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  for (PolicyKind kind : {PolicyKind::kDiagGaussian, PolicyKind::kCategorical})
    for (MnemoPiForm form : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty,
                             MnemoPiForm::kLiteralEq17, MnemoPiForm::kLiteralAlg3}) {
      MnemoPiOptions o = FewSamples(MnemoPiOptions::Default());
      o.form = form;
      PPO ppo = MakePPO(kind);
      RolloutBuffer buf = ppo.MakeRolloutBuffer();
      Rng rng(4);
      FillRollout(ppo, buf, rng);
      MnemoPi anchor(kind, kAnchorObs, ActionDim(kind), o);
      FillMemory(anchor, kind, buf, 0.5f);
      anchor.PrepareRollout(ppo, buf, 2);
      ASSERT_TRUE(anchor.active()) << ToString(form);
      ppo.Update(buf, rng, &anchor);  // warm-up
      const long n = mnemo::testing::CountAllocations([&] { ppo.Update(buf, rng, &anchor); });
      EXPECT_EQ(n, 0) << ToString(form) << " kind " << static_cast<int>(kind);
    }
}

void ExpectInvalid(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no InvalidArgument for " << field;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(MnemoPiAnchor, BadOptionsAreRefusedNamingTheField) {
  const auto with = [](auto change) {
    MnemoPiOptions o = MnemoPiOptions::Default();
    change(o);
    return o;
  };
  const std::vector<std::pair<MnemoPiOptions, std::string>> bad = {
      {with([](MnemoPiOptions& o) { o.period = 0; }), "mnemo_pi.period: must be >= 1 (got 0)"},
      {with([](MnemoPiOptions& o) { o.alignment.rho = -1.0; }), "mnemo_pi.alignment.rho"},
      {with([](MnemoPiOptions& o) { o.alignment.rho = std::nan(""); }), "mnemo_pi.alignment.rho"},
      {with([](MnemoPiOptions& o) { o.penalty_coef = 0.0; }), "mnemo_pi.penalty_coef"},
      {with([](MnemoPiOptions& o) { o.history = HistoryForm::kMixture; }), "mnemo_pi.history"},
      {with([](MnemoPiOptions& o) { o.retrieval.temperature = -1.0; }),
       "mnemo_pi.retrieval.temperature"},
      {with([](MnemoPiOptions& o) { o.sinkhorn.epsilon = 0.0; }), "mnemo_pi.sinkhorn.epsilon"},
      {with([](MnemoPiOptions& o) { o.sample_fusion.samples = 1; }),
       "mnemo_pi.sample_fusion.samples"},
      {with([](MnemoPiOptions& o) { o.form = static_cast<MnemoPiForm>(9); }), "mnemo_pi.form"},
  };
  for (const auto& [options, field] : bad) {
    ExpectInvalid([&] { options.Validate(); }, field);
    ExpectInvalid([&] { MnemoPi(PolicyKind::kDiagGaussian, kAnchorObs, 2, options); }, field);
  }
  ExpectInvalid([&] { with([](MnemoPiOptions& o) { o.period = -3; }).Validate("train.mnemo_pi"); },
                "train.mnemo_pi.period: must be >= 1 (got -3)");
  MnemoPiOptions reverse = MnemoPiOptions::Default();
  reverse.alignment.kl = ProxKL::kReverse;
  ExpectInvalid([&] { MnemoPi(PolicyKind::kCategorical, kAnchorObs, 3, reverse); },
                "mnemo_pi.alignment.kl");
  MnemoPi(PolicyKind::kDiagGaussian, kAnchorObs, 2,
          reverse);  // the Gaussian has App. C's root find
  ExpectInvalid([&] { MnemoPi(PolicyKind::kDiagGaussian, 0, 2, MnemoPiOptions::Default()); },
                "mnemo_pi.obs_dim");
  ExpectInvalid([] { ParseMnemoPiForm("ratio", "mnemo_pi.form"); }, "mnemo_pi.form");
  EXPECT_EQ(ParseMnemoPiForm("literal_alg3"), MnemoPiForm::kLiteralAlg3);
  for (MnemoPiForm f : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty,
                        MnemoPiForm::kLiteralEq17, MnemoPiForm::kLiteralAlg3})
    EXPECT_EQ(ParseMnemoPiForm(ToString(f)), f);
  // The presets are valid; the calls check their arguments.
  MnemoPiOptions::LiteralEq17().Validate();
  MnemoPiOptions::LiteralAlg3().Validate();
  PPO ppo = MakePPO(PolicyKind::kDiagGaussian);
  RolloutBuffer buf = ppo.MakeRolloutBuffer();
  MnemoPi anchor(PolicyKind::kDiagGaussian, kAnchorObs, 2, MnemoPiOptions::Default());
  ExpectInvalid([&] { anchor.PrepareRollout(ppo, buf, 0); }, "mnemo_pi.iteration");
  PPO cat = MakePPO(PolicyKind::kCategorical);
  RolloutBuffer cat_buf = cat.MakeRolloutBuffer();
  ExpectInvalid([&] { anchor.PrepareRollout(cat, cat_buf, 1); }, "mnemo_pi.ppo");
}

TEST(MnemoPiAnchor, ConfigKeysReadBackWhatTheyWrite) {
  TrainConfig c;
  const std::vector<ConfigKey> keys = MnemoPiConfigKeys();
  ASSERT_FALSE(keys.empty());
  for (const ConfigKey& key : keys) {
    EXPECT_EQ(key.name.rfind("mnemo_pi.", 0), 0u) << key.name;
    const std::string text = key.get(c);
    key.set(c, YAML::Load(text), key.name);
    EXPECT_EQ(key.get(c), text) << key.name;
  }
  const auto find = [&](const std::string& name) -> const ConfigKey& {
    for (const ConfigKey& k : keys)
      if (k.name == name) return k;
    ADD_FAILURE() << "no key " << name;
    return keys.front();
  };
  find("mnemo_pi.preset").set(c, YAML::Load("literal_alg3"), "mnemo_pi.preset");
  EXPECT_EQ(c.mnemo_pi.form, MnemoPiForm::kLiteralAlg3);
  EXPECT_TRUE(c.mnemo_pi.store_before_retrieval);
  find("mnemo_pi.alignment.rho").set(c, YAML::Load(".inf"), "mnemo_pi.alignment.rho");
  EXPECT_TRUE(std::isinf(c.mnemo_pi.alignment.rho));
  find("mnemo_pi.form").set(c, YAML::Load("align_kl_penalty"), "mnemo_pi.form");
  EXPECT_EQ(c.mnemo_pi.form, MnemoPiForm::kAlignKLPenalty);
  find("mnemo_pi.sample_fusion.sinkhorn.epsilon")
      .set(c, YAML::Load("0.25"), "mnemo_pi.sample_fusion.sinkhorn.epsilon");
  EXPECT_EQ(c.mnemo_pi.sample_fusion.fusion.sinkhorn.epsilon, 0.25);
  ExpectInvalid([&] { find("mnemo_pi.form").set(c, YAML::Load("ratio"), "mnemo_pi.form"); },
                "mnemo_pi.form");
  ExpectInvalid([&] { find("mnemo_pi.preset").set(c, YAML::Load("literal"), "mnemo_pi.preset"); },
                "mnemo_pi.preset");
}

}  // namespace
}  // namespace mnemo::agents
