// Shared checks of the environment tests (tests/envs/*_test.cc).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"

namespace mnemo::envs::testing {

// The MuJoCo task inside a registry-made env.
inline MujocoEnv& AsMujoco(Env& env) {
  auto* m = dynamic_cast<MujocoEnv*>(&env.Unwrapped());
  if (m == nullptr) throw std::logic_error(env.id() + " is not a MuJoCo task");
  return *m;
}

inline Eigen::VectorXd Vec(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// The tests' random policy: n draws of U(−bound, bound), in order.
inline Eigen::VectorXd RandomAction(Rng& rng, int n, double bound = 1.0) {
  Eigen::VectorXd a(n);
  for (int i = 0; i < n; ++i) a(i) = rng.Uniform(-bound, bound);
  return a;
}

// One draw of U(low(i), high(i)) per entry of the Box `space`, in order.
inline Eigen::VectorXd RandomAction(const Space& space, Rng& rng) {
  Eigen::VectorXd a(space.dim());
  for (int i = 0; i < space.dim(); ++i) a(i) = rng.Uniform(space.low()(i), space.high()(i));
  return a;
}

// The registry entry of `id`: Make's TimeLimit, the reward threshold (or none) and the family.
inline void ExpectRegistered(const std::string& id,
                             int max_episode_steps,
                             std::optional<double> reward_threshold,
                             const std::string& family) {
  const EnvSpec& spec = FindEnv(id);
  EXPECT_EQ(spec.max_episode_steps, max_episode_steps) << id;
  ASSERT_EQ(spec.reward_threshold.has_value(), reward_threshold.has_value()) << id;
  if (reward_threshold) {
    EXPECT_EQ(*spec.reward_threshold, *reward_threshold) << id;
  }
  EXPECT_EQ(spec.family, family) << id;
}

// A MuJoCo task's spaces as Make(id) builds them: a float64 observation Box of `observation_dim`
// (which the first Reset fills), a float32 action Box with the same bounds on every entry, and
// the env's dt.
struct MujocoSpaces {
  int observation_dim;
  int action_dim;
  double action_low, action_high;
  double dt;
};

inline void ExpectMujocoSpaces(const std::string& id, const MujocoSpaces& s) {
  auto env = Make(id);
  EXPECT_EQ(env->id(), id);
  EXPECT_EQ(env->observation_space().dim(), s.observation_dim) << id;
  EXPECT_EQ(env->observation_space().dtype(), DType::kFloat64) << id;
  EXPECT_EQ(env->Reset(0).size(), s.observation_dim) << id;
  const Space& a = env->action_space();
  EXPECT_EQ(a.dim(), s.action_dim) << id;
  EXPECT_EQ(a.dtype(), DType::kFloat32) << id;
  EXPECT_EQ(a.low(), Eigen::VectorXd::Constant(s.action_dim, s.action_low)) << id;
  EXPECT_EQ(a.high(), Eigen::VectorXd::Constant(s.action_dim, s.action_high)) << id;
  EXPECT_DOUBLE_EQ(env->dt(), s.dt) << id;
}

// Σ over bodies of |cfrc_ext_b|² (all 6 entries), as the spec's reference rollouts report it.
inline double SumCfrcExtSquared(const MujocoEnv& env) {
  double s = 0.0;
  for (int i = 0; i < 6 * env.model()->nbody; ++i)
    s += env.data()->cfrc_ext[i] * env.data()->cfrc_ext[i];
  return s;
}

// specs/gymnasium-envs.md §18: reset without noise, ctrl = 0, 20 env steps. The spec prints qpos
// and qvel to 6 decimals, so they must agree to half a unit of the 6th decimal;
// `cfrc_tolerance` is half a unit of the last digit printed for Σ cfrc_ext².
struct ReferenceRollout {
  std::string id;
  Options zero_noise;  // the task's option that switches the reset noise off
  std::vector<double> qpos, qvel;
  double sum_cfrc_ext_sq;
  double cfrc_tolerance;
  int ncon;
  // Run MuJoCo's solver cold (mjDSBL_WARMSTART). Only for models where MuJoCo 2.2.2's Newton
  // solver, warm-started, stops short of the converged constraint solution that the spec printed
  // (see hopper_test.cc); Gymnasium itself runs warm.
  bool cold_solver = false;
};

inline void ExpectReferenceRollout(const ReferenceRollout& ref) {
  auto env = MakeUnlimited(ref.id, ref.zero_noise);
  MujocoEnv& m = AsMujoco(*env);
  if (ref.cold_solver) m.MutableModel()->opt.disableflags |= mjDSBL_WARMSTART;
  env->Reset(0);
  ASSERT_EQ(m.qpos(), m.init_qpos()) << "zero reset noise must give qpos0";
  for (int t = 0; t < 20; ++t) env->Step(Eigen::VectorXd::Zero(m.model()->nu));
  EXPECT_NEAR(m.data()->time, 20 * m.dt(), 1e-12);
  const Eigen::VectorXd q = m.qpos(), v = m.qvel();
  ASSERT_EQ(q.size(), static_cast<Eigen::Index>(ref.qpos.size()));
  ASSERT_EQ(v.size(), static_cast<Eigen::Index>(ref.qvel.size()));
  for (Eigen::Index i = 0; i < q.size(); ++i)
    EXPECT_NEAR(q(i), ref.qpos[i], 5e-7 + 1e-12) << ref.id << " qpos[" << i << "]";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    EXPECT_NEAR(v(i), ref.qvel[i], 5e-7 + 1e-12) << ref.id << " qvel[" << i << "]";
  EXPECT_NEAR(SumCfrcExtSquared(m), ref.sum_cfrc_ext_sq, ref.cfrc_tolerance) << ref.id;
  EXPECT_EQ(m.data()->ncon, ref.ncon) << ref.id;
}

// Two copies with the same seed give bit-identical observations and rewards under the same
// (seeded) action sequence; a different seed gives a different first observation.
inline void ExpectDeterministic(const std::string& id, const Options& options = {}) {
  auto a = Make(id, options), b = Make(id, options), c = Make(id, options);
  Eigen::VectorXd oa = a->Reset(123), ob = b->Reset(123), oc = c->Reset(124);
  ASSERT_EQ(oa, ob);
  EXPECT_NE(oa, oc);
  Rng actions(7);
  const Space& space = a->action_space();
  for (int t = 0; t < 200; ++t) {
    const Eigen::VectorXd act = RandomAction(space, actions);
    const StepResult ra = a->Step(act), rb = b->Step(act);
    ASSERT_EQ(ra.observation, rb.observation) << "step " << t;
    ASSERT_EQ(ra.reward, rb.reward) << "step " << t;
    ASSERT_EQ(ra.terminated, rb.terminated);
    if (ra.terminated || ra.truncated) {
      oa = a->Reset();
      ob = b->Reset();
      ASSERT_EQ(oa, ob);
    }
  }
}

// A wrong-size or non-finite action throws InvalidArgument naming the action and leaves the
// state (qpos, qvel, time) exactly as it was.
inline void ExpectBadActionsLeaveStateUntouched(const std::string& id) {
  auto env = Make(id);
  MujocoEnv& m = AsMujoco(*env);
  env->Reset(5);
  env->Step(Eigen::VectorXd::Constant(m.model()->nu, 0.1));
  const Eigen::VectorXd q = m.qpos(), v = m.qvel();
  const double time = m.data()->time;
  const int nu = m.model()->nu;
  Eigen::VectorXd nan_action = Eigen::VectorXd::Zero(nu), inf_action = Eigen::VectorXd::Zero(nu);
  nan_action(nu - 1) = std::nan("");
  inf_action(0) = INFINITY;
  for (const Eigen::VectorXd& bad : {Eigen::VectorXd(Eigen::VectorXd::Zero(nu + 1)),
                                     Eigen::VectorXd(), nan_action, inf_action}) {
    try {
      env->Step(bad);
      ADD_FAILURE() << id << ": a bad action was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("action"), std::string::npos) << e.what();
    }
    EXPECT_EQ(m.qpos(), q);
    EXPECT_EQ(m.qvel(), v);
    EXPECT_EQ(m.data()->time, time);
  }
}

// The named reward terms in info add up to the reward, on every step of a random rollout.
inline void ExpectRewardTermsAddUp(const std::string& id,
                                   const std::vector<std::string>& terms,
                                   const Options& options = {}) {
  auto env = Make(id, options);
  env->Reset(11);
  Rng actions(3);
  const Space& space = env->action_space();
  for (int t = 0; t < 300; ++t) {
    const StepResult r = env->Step(RandomAction(space, actions));
    double sum = 0.0;
    for (const std::string& term : terms) {
      ASSERT_TRUE(r.info.count(term)) << id << " info lacks " << term;
      sum += r.info.at(term);
    }
    EXPECT_NEAR(sum, r.reward, 1e-12 * (1.0 + std::abs(r.reward))) << id << " step " << t;
    if (r.terminated || r.truncated) env->Reset();
  }
}

// Reset noise (specs/gymnasium-envs.md, each task's "reset noise"): over `draws` resets of
// MakeUnlimited(id, options), seeded once, every entry of qpos − init_qpos is U(−qpos_scale,
// qpos_scale) and every entry of qvel − init_qvel is U(−qvel_scale, qvel_scale) or
// qvel_scale · N(0, 1): bounds (uniform: inside, extremes within 1% of them; normal: beyond 3σ
// somewhere), mean and second moment of each entry within 5 standard errors, and for the normal
// its fourth moment (3σ⁴; a uniform's is 1.8σ⁴) and the share of draws beyond σ (31.73%). Each
// reset returns the task's Observation(); `check`, if given, sees the env and that observation
// after every reset.
enum class Noise { kUniform, kNormal };
using ResetCheck = std::function<void(MujocoEnv&, const Eigen::VectorXd& observation)>;

inline void ExpectResetNoise(const std::string& id,
                             const Options& options,
                             double qpos_scale,
                             Noise qvel_noise,
                             double qvel_scale,
                             int draws = 4000,
                             const ResetCheck& check = {}) {
  auto env = MakeUnlimited(id, options);
  MujocoEnv& m = AsMujoco(*env);
  const int nq = m.model()->nq, nv = m.model()->nv, n = draws;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(nq + nv), sum_sq = sum, sum_4 = sum;
  double max_q = 0, max_v = 0;
  long beyond_sigma = 0;
  env->Reset(99);
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd obs = env->Reset();
    EXPECT_EQ(obs, m.Observation()) << id << " reset " << k;
    if (check) check(m, obs);
    Eigen::VectorXd d(nq + nv);
    d << m.qpos() - m.init_qpos(), m.qvel() - m.init_qvel();
    sum += d;
    sum_sq += d.cwiseProduct(d);
    sum_4 += d.cwiseProduct(d).cwiseProduct(d).cwiseProduct(d);
    max_q = std::max(max_q, d.head(nq).cwiseAbs().maxCoeff());
    max_v = std::max(max_v, d.tail(nv).cwiseAbs().maxCoeff());
    for (int i = nq; i < nq + nv; ++i) beyond_sigma += std::abs(d(i)) > qvel_scale;
  }
  // U(−s, s): mean 0, variance s²/3, Var(U²) = 4s⁴/45 = 0.8 · variance².
  const auto expect_uniform = [&](int from, int to, double max_abs, double s) {
    const double var = s * s / 3;
    EXPECT_LE(max_abs, s) << id;
    EXPECT_GT(max_abs, 0.99 * s) << id;
    for (int i = from; i < to; ++i) {
      EXPECT_NEAR(sum(i) / n, 0.0, 5 * std::sqrt(var / n)) << id << " entry " << i;
      EXPECT_NEAR(sum_sq(i) / n, var, 5 * var * std::sqrt(0.8 / n)) << id << " entry " << i;
    }
  };
  expect_uniform(0, nq, max_q, qpos_scale);
  if (qvel_noise == Noise::kUniform) {
    expect_uniform(nq, nq + nv, max_v, qvel_scale);
    return;
  }
  // s · N(0, 1): variance s², Var(Z²) = 2s⁴, E[Z⁴] = 3s⁴ with Var(Z⁴) = 96s⁸.
  const double var = qvel_scale * qvel_scale;
  EXPECT_GT(max_v, 3 * qvel_scale) << id;  // P(|Z| > 3σ) ≈ 0.27%
  for (int i = nq; i < nq + nv; ++i) {
    EXPECT_NEAR(sum(i) / n, 0.0, 5 * std::sqrt(var / n)) << id << " entry " << i;
    EXPECT_NEAR(sum_sq(i) / n, var, 5 * var * std::sqrt(2.0 / n)) << id << " entry " << i;
    EXPECT_NEAR(sum_4(i) / n, 3 * var * var, 5 * var * var * std::sqrt(96.0 / n))
        << id << " entry " << i;
  }
  const double p = 0.3173, total = static_cast<double>(nv) * n;
  EXPECT_NEAR(beyond_sigma / total, p, 5 * std::sqrt(p * (1 - p) / total)) << id;
}

// Steps the already reset `env` with action(t) (zeros if not given) for t = 1 … steps: never
// terminated, truncated at step `steps` and not before.
inline void ExpectTruncatesAt(Env& env,
                              int steps,
                              const std::function<Eigen::VectorXd(int t)>& action = {}) {
  for (int t = 1; t <= steps; ++t) {
    const StepResult r =
        env.Step(action ? action(t) : Eigen::VectorXd::Zero(env.action_space().dim()));
    ASSERT_FALSE(r.terminated) << env.id() << " step " << t;
    ASSERT_EQ(r.truncated, t == steps) << env.id() << " step " << t;
  }
}

// The same for Make(id, options) reset with seed 0, under zero actions.
inline void ExpectTruncatesAt(const std::string& id, int steps, const Options& options = {}) {
  auto env = Make(id, options);
  env->Reset(0);
  ExpectTruncatesAt(*env, steps);
}

// Make(id, options) throws InvalidArgument whose message names `named`.
inline void ExpectOptionRejected(const std::string& id,
                                 const Options& options,
                                 const std::string& named) {
  try {
    Make(id, options);
    ADD_FAILURE() << id << " accepted " << named;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
  }
}

// An unknown option (given `value`) is rejected naming it and listing `valid` among the valid
// ones.
inline void ExpectUnknownOptionRejected(const std::string& id,
                                        const std::string& unknown,
                                        const std::string& valid,
                                        const OptionValue& value = 1.0) {
  try {
    Make(id, {{unknown, value}});
    ADD_FAILURE() << id << ": option " << unknown << " accepted";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(unknown), std::string::npos) << what;
    EXPECT_NE(what.find(valid), std::string::npos) << what;  // listed as valid
  }
}

// v5 steps exactly like v4 from the same seed under the same random actions (observations and
// rewards bit-identical); `renamed` pairs a v4 info term with its v5 name, which v5 reports
// instead of the v4 one.
inline void ExpectV5StepsLikeV4(const std::string& v4_id,
                                const std::string& v5_id,
                                const std::vector<std::pair<std::string, std::string>>& renamed,
                                int steps = 50) {
  auto v4 = MakeUnlimited(v4_id), v5 = MakeUnlimited(v5_id);
  ASSERT_EQ(v4->Reset(8), v5->Reset(8));
  Rng rng(9);
  for (int t = 0; t < steps; ++t) {
    const Eigen::VectorXd a = RandomAction(v4->action_space(), rng);
    const StepResult r4 = v4->Step(a), r5 = v5->Step(a);
    ASSERT_EQ(r4.observation, r5.observation) << t;
    ASSERT_EQ(r4.reward, r5.reward) << t;
    for (const auto& [old_name, new_name] : renamed) {
      ASSERT_EQ(r4.info.at(old_name), r5.info.at(new_name)) << t;
      ASSERT_EQ(r5.info.count(old_name), 0u) << t;
    }
  }
}

// A probe of task.IsHealthy() at the initial state with one entry changed: healthy_with(i, x) sets
// qpos[i] = x for i < nq and qvel[i − nq] = x otherwise.
template <class Task>
auto HealthyWith(Task& task) {
  return [&task](int index, double value) {
    Eigen::VectorXd q = task.init_qpos(), v = task.init_qvel();
    const auto nq = static_cast<int>(q.size());
    if (index < nq)
      q(index) = value;
    else
      v(index - nq) = value;
    task.SetState(q, v);
    return task.IsHealthy();
  };
}

}  // namespace mnemo::envs::testing
