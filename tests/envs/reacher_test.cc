// Reacher-v4/v5 against specs/gymnasium-envs.md §7 (semantics), §13.6 (compiled model), §17.1.6
// (pre- vs post-step distance), §18 (rollout).
#include "envs/mujoco/reacher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;

Reacher& AsReacher(Env& env) {
  return dynamic_cast<Reacher&>(env.Unwrapped());
}

// xpos_fingertip − xpos_target recomputed from the env's current qpos alone: forward kinematics on
// scratch data of the same model (Reacher has no mocap bodies, so qpos is all mj_kinematics reads).
// The caller keeps the scratch data: making and copying a whole mjData per call made the 4000-reset
// test below take over a minute under ASan.
struct ScratchData {
  explicit ScratchData(const MujocoEnv& env) : model(env.model()), data(mj_makeData(model)) {}
  ~ScratchData() { mj_deleteData(data); }
  ScratchData(const ScratchData&) = delete;
  ScratchData& operator=(const ScratchData&) = delete;
  const mjModel* model;
  mjData* data;
};

Eigen::Vector3d FreshFingertipToTarget(const MujocoEnv& env, ScratchData& scratch) {
  const mjModel* m = env.model();
  MNEMO_CHECK(scratch.model == m) << "scratch data of another model";
  mjData* d = scratch.data;
  mju_copy(d->qpos, env.data()->qpos, m->nq);
  mj_kinematics(m, d);
  const int tip = mj_name2id(m, mjOBJ_BODY, "fingertip"),
            target = mj_name2id(m, mjOBJ_BODY, "target");
  return Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * tip) -
         Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * target);
}

TEST(Reacher, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Reacher-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 4);
  EXPECT_EQ(m->nv, 4);
  EXPECT_EQ(m->nu, 2);
  EXPECT_EQ(m->nbody, 5);
  EXPECT_EQ(m->njnt, 4);
  EXPECT_EQ(m->ngeom, 10);
  EXPECT_EQ(m->nsite, 0);
  EXPECT_EQ(m->na, 0);
  EXPECT_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.gravity[0], 0.0);
  EXPECT_EQ(m->opt.gravity[1], 0.0);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.iterations, 100);
  EXPECT_EQ(m->opt.tolerance, 1e-8);
  // §13.6 bodies (6 significant digits): world, body0, body1, fingertip, target.
  const double mass[] = {0, 0.035605, 0.035605, 0.004189, 0.003054};
  const double inertia[][3] = {{0, 0, 0},
                               {3.91757e-05, 3.91757e-05, 1.73835e-06},
                               {3.91757e-05, 3.91757e-05, 1.73835e-06},
                               {1.67552e-07, 1.67552e-07, 1.67552e-07},
                               {9.89375e-08, 9.89375e-08, 9.89375e-08}};
  const double pos[][3] = {{0, 0, 0}, {0, 0, 0.01}, {0.1, 0, 0}, {0.11, 0, 0}, {0.1, -0.1, 0.01}};
  const double com_x[] = {0, 0.05, 0.05, 0, 0};
  const int parent[] = {0, 0, 1, 2, 0};
  double total = 0;
  for (int b = 0; b < 5; ++b) {
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-7) << "body " << b;  // printed to 6 decimals
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m->body_inertia[3 * b + k], inertia[b][k], 5e-6 * inertia[b][k] + 1e-15) << b;
      EXPECT_NEAR(m->body_pos[3 * b + k], pos[b][k], 1e-12) << b;
    }
    EXPECT_NEAR(m->body_ipos[3 * b], com_x[b], 1e-12) << b;
    EXPECT_EQ(m->body_parentid[b], parent[b]) << b;
    total += m->body_mass[b];
  }
  EXPECT_NEAR(total, 0.078452, 5e-7);
  // Joints: joint0 unlimited, joint1 ±3 rad, the target's slides ±0.27 with refs ⇒ qpos0.
  const double qpos0[] = {0, 0, 0.1, -0.1};
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(m->jnt_qposadr[j], j);
    EXPECT_EQ(m->qpos0[j], qpos0[j]) << j;
    EXPECT_EQ(m->dof_damping[j], j < 2 ? 1.0 : 0.0) << j;
    EXPECT_EQ(m->dof_armature[j], j < 2 ? 1.0 : 0.0) << j;
    EXPECT_EQ(m->jnt_stiffness[j], 0.0) << j;
  }
  EXPECT_EQ(m->jnt_type[0], mjJNT_HINGE);
  EXPECT_EQ(m->jnt_type[1], mjJNT_HINGE);
  EXPECT_EQ(m->jnt_type[2], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_type[3], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_limited[0], 0);
  EXPECT_EQ(m->jnt_limited[1], 1);
  EXPECT_EQ(m->jnt_range[2], -3.0);
  EXPECT_EQ(m->jnt_range[3], 3.0);
  for (int j = 2; j < 4; ++j) {
    EXPECT_EQ(m->jnt_limited[j], 1);
    EXPECT_EQ(m->jnt_range[2 * j], -0.27);
    EXPECT_EQ(m->jnt_range[2 * j + 1], 0.27);
  }
  const double axis[][3] = {{0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}};  // hinges about z
  for (int j = 0; j < 4; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m->jnt_axis[3 * j + k], axis[j][k]) << j;
  // Geoms: no contacts at all (contype 0 everywhere); conaffinity 1 only on the arm's geoms.
  const int conaffinity[] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 0};
  const double radius[] = {1, 0.02, 0.02, 0.02, 0.02, 0.011, 0.01, 0.01, 0.01, 0.009};
  for (int g = 0; g < 10; ++g) {
    EXPECT_EQ(m->geom_contype[g], 0) << g;
    EXPECT_EQ(m->geom_conaffinity[g], conaffinity[g]) << g;
    EXPECT_EQ(m->geom_condim[g], 3) << g;
    EXPECT_EQ(m->geom_friction[3 * g], 1.0) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 1], 0.1) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 2], 0.1) << g;
    EXPECT_NEAR(m->geom_size[3 * g], radius[g], 1e-12) << g;
  }
  EXPECT_NEAR(m->geom_size[3 * 1 + 1], 0.3, 1e-12);   // wall half-length
  EXPECT_NEAR(m->geom_size[3 * 5 + 1], 0.01, 1e-12);  // root cylinder half-height
  EXPECT_NEAR(m->geom_size[3 * 6 + 1], 0.05, 1e-12);  // link half-length
  for (int a = 0; a < 2; ++a) {
    EXPECT_EQ(m->actuator_trnid[2 * a], a);
    EXPECT_EQ(m->actuator_gear[6 * a], 200.0);
    EXPECT_EQ(m->actuator_ctrllimited[a], 1);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
  }
}

// §18: from qpos0 with qvel = 0 and ctrl = 0 the arm stays at rest (gravity is along the hinge
// axes; the target is unactuated). The reset always draws a goal, so the state is set by hand.
TEST(Reacher, ZeroActionRolloutFromQpos0MatchesTheSpecReference) {
  for (const char* id : {"Reacher-v4", "Reacher-v5"}) {
    auto env = MakeUnlimited(id);
    MujocoEnv& m = AsMujoco(*env);
    env->Reset(0);
    m.SetState(m.init_qpos(), m.init_qvel());
    for (int t = 0; t < 20; ++t) env->Step(Eigen::VectorXd::Zero(2));
    EXPECT_NEAR(m.data()->time, 0.4, 1e-12);
    const double qpos[] = {0, 0, 0.1, -0.1};
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(m.qpos()(i), qpos[i], 5e-7 + 1e-12) << id << " qpos " << i;
      EXPECT_NEAR(m.qvel()(i), 0.0, 5e-7 + 1e-12) << id << " qvel " << i;
    }
    EXPECT_EQ(testing::SumCfrcExtSquared(m), 0.0);
    EXPECT_EQ(m.data()->ncon, 0);
  }
}

TEST(Reacher, SpacesTimingAndRegistration) {
  for (const char* id : {"Reacher-v4", "Reacher-v5"}) {
    const bool v5 = std::string(id) == "Reacher-v5";
    testing::ExpectMujocoSpaces(id, {v5 ? 10 : 11, 2, -1.0, 1.0, 0.02});
    testing::ExpectRegistered(id, 50, -3.75, "mujoco");
  }
}

TEST(Reacher, ObservationIsAngleCosSinTargetVelocitiesAndFingertipToTarget) {
  for (const char* id : {"Reacher-v4", "Reacher-v5"}) {
    auto env = MakeUnlimited(id);
    Reacher& r = AsReacher(*env);
    env->Reset(1);
    Eigen::Vector4d q(0.7, -2.1, 0.13, -0.05), v(1.5, -0.25, 0.0, 0.0);
    r.SetState(q, v);
    const Eigen::VectorXd obs = r.Observation();
    EXPECT_EQ(obs(0), std::cos(q(0)));
    EXPECT_EQ(obs(1), std::cos(q(1)));
    EXPECT_EQ(obs(2), std::sin(q(0)));
    EXPECT_EQ(obs(3), std::sin(q(1)));
    EXPECT_EQ(obs(4), q(2));
    EXPECT_EQ(obs(5), q(3));
    EXPECT_EQ(obs(6), v(0));
    EXPECT_EQ(obs(7), v(1));
    // Fingertip = 0.1·(cos q0, sin q0) + 0.11·(cos(q0+q1), sin(q0+q1)); the target sits at
    // qpos[2:4] (the slides' refs), both at z = 0.01.
    const double tx = 0.1 * std::cos(q(0)) + 0.11 * std::cos(q(0) + q(1));
    const double ty = 0.1 * std::sin(q(0)) + 0.11 * std::sin(q(0) + q(1));
    EXPECT_NEAR(obs(8), tx - q(2), 1e-15);
    EXPECT_NEAR(obs(9), ty - q(3), 1e-15);
    if (std::string(id) == "Reacher-v4") {
      ASSERT_EQ(obs.size(), 11);
      EXPECT_EQ(obs(10), 0.0);  // z
    } else {
      EXPECT_EQ(obs.size(), 10);  // v5 drops z
    }
  }
}

TEST(Reacher, V4RewardUsesTheDistanceBeforeTheStep) {
  auto env = MakeUnlimited("Reacher-v4");
  Reacher& r = AsReacher(*env);
  env->Reset(3);
  double before = r.FingertipToTarget().norm();  // from the reset's mj_forward
  Rng rng(5);
  for (int t = 0; t < 40; ++t) {
    const Eigen::Vector2d a(rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const StepResult s = env->Step(a);
    EXPECT_EQ(s.info.at("reward_dist"), -before) << t;
    EXPECT_EQ(s.info.at("reward_ctrl"), -a.squaredNorm()) << t;
    EXPECT_EQ(s.info.at("distance"), before) << t;
    EXPECT_EQ(s.reward, -before - a.squaredNorm()) << t;
    // The observation's difference is the (stale) one after this step: the next step's distance.
    const double after = s.observation.tail(3).norm();
    EXPECT_NE(after, before) << t;  // the arm moved, so the two readings differ
    before = after;
  }
}

TEST(Reacher, V5RewardUsesTheDistanceAfterTheStepAndItsWeights) {
  const double w_dist = 2.5, w_ctrl = 0.3;
  auto plain = MakeUnlimited("Reacher-v5");
  auto weighted = MakeUnlimited(
      "Reacher-v5", {{"reward_dist_weight", w_dist}, {"reward_control_weight", w_ctrl}});
  Reacher& r = AsReacher(*plain);
  plain->Reset(3);
  weighted->Reset(3);
  Rng rng(5);
  for (int t = 0; t < 40; ++t) {
    const Eigen::Vector2d a(rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const StepResult s = plain->Step(a), w = weighted->Step(a);
    const double after = r.FingertipToTarget().norm();
    EXPECT_EQ(s.info.at("reward_dist"), -after) << t;
    EXPECT_NEAR(after, s.observation.tail(2).norm(), 1e-15) << t;  // z is 0
    EXPECT_EQ(s.info.at("reward_ctrl"), -a.squaredNorm()) << t;
    ASSERT_EQ(w.observation, s.observation);  // the weights change the reward only
    EXPECT_EQ(w.info.at("reward_dist"), -w_dist * after) << t;
    EXPECT_EQ(w.info.at("reward_ctrl"), -w_ctrl * a.squaredNorm()) << t;
  }
}

TEST(Reacher, ObservationAndRewardReadTheStaleXposOfTheLastInternalEvaluation) {
  for (const char* id : {"Reacher-v4", "Reacher-v5"}) {
    auto env = MakeUnlimited(id);
    Reacher& r = AsReacher(*env);
    env->Reset(4);
    const StepResult s = env->Step(Eigen::Vector2d(1.0, -1.0));
    ScratchData scratch(r);
    const Eigen::Vector3d stale = r.FingertipToTarget(), fresh = FreshFingertipToTarget(r, scratch);
    EXPECT_EQ(s.observation.segment(8, 2), stale.head(2)) << id;
    EXPECT_GT((stale - fresh).norm(), 1e-6) << id << ": xpos was refreshed after the step";
  }
}

TEST(Reacher, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("Reacher-v4", {"reward_dist", "reward_ctrl"});
  testing::ExpectRewardTermsAddUp("Reacher-v5", {"reward_dist", "reward_ctrl"});
  testing::ExpectRewardTermsAddUp("Reacher-v5", {"reward_dist", "reward_ctrl"},
                                  {{"reward_dist_weight", 3.0}, {"reward_control_weight", 0.1}});
}

TEST(Reacher, ControlCostSeesTheRawActionWhileMujocoClampsTheTorque) {
  auto raw = MakeUnlimited("Reacher-v4"), clipped = MakeUnlimited("Reacher-v4");
  raw->Reset(6);
  clipped->Reset(6);
  const StepResult a = raw->Step(Eigen::Vector2d(2.0, -3.0));
  const StepResult b = clipped->Step(Eigen::Vector2d(1.0, -1.0));
  EXPECT_EQ(a.observation, b.observation);
  EXPECT_EQ(a.info.at("reward_ctrl"), -13.0);
  EXPECT_EQ(b.info.at("reward_ctrl"), -2.0);
}

TEST(Reacher, ResetDrawsArmNoiseAGoalInsideTheDiscAndAStillTarget) {
  auto env = MakeUnlimited("Reacher-v4");
  Reacher& r = AsReacher(*env);
  ScratchData scratch(r);
  const int n = 4000;
  const double s = 0.1, var_arm = s * s / 3, sv = 0.005, var_vel = sv * sv / 3;
  const double radius = 0.2, var_goal = radius * radius / 4;  // uniform disc: E[x²] = R²/4
  Eigen::Vector4d sum = Eigen::Vector4d::Zero(), sum_sq = Eigen::Vector4d::Zero();
  Eigen::Vector2d goal_sum = Eigen::Vector2d::Zero(), goal_sq = Eigen::Vector2d::Zero();
  double max_arm = 0, max_vel = 0, max_norm = 0;
  int inner = 0;  // goals with norm < R/2: a quarter of the disc's area
  env->Reset(99);
  for (int k = 0; k < n; ++k) {
    env->Reset();
    const Eigen::VectorXd q = r.qpos(), v = r.qvel();
    ASSERT_EQ(v(2), 0.0);
    ASSERT_EQ(v(3), 0.0);
    const Eigen::Vector4d d(q(0), q(1), v(0), v(1));  // qpos0[0:2] = 0
    sum += d;
    sum_sq += d.cwiseProduct(d);
    max_arm = std::max({max_arm, std::abs(q(0)), std::abs(q(1))});
    max_vel = std::max({max_vel, std::abs(v(0)), std::abs(v(1))});
    const Eigen::Vector2d g = q.tail(2);
    goal_sum += g;
    goal_sq += g.cwiseProduct(g);
    max_norm = std::max(max_norm, g.norm());
    inner += g.norm() < radius / 2;
    // The first observation's difference is consistent with the goal just drawn.
    ASSERT_NEAR((r.FingertipToTarget() - FreshFingertipToTarget(r, scratch)).norm(), 0.0, 1e-15);
  }
  EXPECT_LE(max_arm, s);
  EXPECT_GT(max_arm, 0.99 * s);
  EXPECT_LE(max_vel, sv);
  EXPECT_GT(max_vel, 0.99 * sv);
  EXPECT_LT(max_norm, radius);
  EXPECT_GT(max_norm, 0.99 * radius);
  for (int i = 0; i < 4; ++i) {
    const double var = i < 2 ? var_arm : var_vel;
    EXPECT_NEAR(sum(i) / n, 0.0, 5 * std::sqrt(var / n)) << i;
    EXPECT_NEAR(sum_sq(i) / n, var, 5 * var * std::sqrt(0.8 / n)) << i;  // Var(U²) = 4s⁴/45
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(goal_sum(i) / n, 0.0, 5 * std::sqrt(var_goal / n)) << i;
    // Uniform disc: E[x⁴] = R⁴/8, so Var(x²) = R⁴/16.
    EXPECT_NEAR(goal_sq(i) / n, var_goal, 5 * radius * radius / (4 * std::sqrt(n))) << i;
  }
  EXPECT_NEAR(static_cast<double>(inner) / n, 0.25, 5 * std::sqrt(0.25 * 0.75 / n));
}

TEST(Reacher, NeverTerminatesAndTruncatesAtFiftySteps) {
  auto env = Make("Reacher-v4");
  env->Reset(0);
  testing::ExpectTruncatesAt(*env, 50,
                             [](int) -> Eigen::VectorXd { return Eigen::Vector2d(1, 1); });
}

TEST(Reacher, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Reacher-v4");
  testing::ExpectDeterministic("Reacher-v5");
}

TEST(Reacher, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Reacher-v4");
  testing::ExpectBadActionsLeaveStateUntouched("Reacher-v5");
}

TEST(Reacher, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  // v4 takes no task options: the v5 ones are unknown there.
  for (const char* v5_only : {"reward_dist_weight", "reward_control_weight", "frame_skip"})
    testing::ExpectOptionRejected("Reacher-v4", {{v5_only, 1.0}}, v5_only);
  testing::ExpectUnknownOptionRejected("Reacher-v5", "reward_ctrl_weight", "reward_control_weight",
                                       0.1);
  EXPECT_THROW(Make("Reacher-v5", {{"reward_dist_weight", true}}), InvalidArgument);
  EXPECT_THROW(Make("Reacher-v5", {{"frame_skip", 0.0}}), InvalidArgument);
  EXPECT_THROW(Make("Reacher-v5", {{"xml_file", std::string("no_such_reacher.xml")}}),
               InvalidArgument);
  EXPECT_NO_THROW(Make("Reacher-v5", {{"xml_file", std::string("reacher.xml")}}));
  // A model without the bodies the task reads is rejected naming the body.
  testing::ExpectOptionRejected("Reacher-v5", {{"xml_file", std::string("inverted_pendulum.xml")}},
                                "fingertip");
}

TEST(Reacher, V5FrameSkipChangesDt) {
  auto env = Make("Reacher-v5", {{"frame_skip", 4.0}});
  EXPECT_DOUBLE_EQ(env->dt(), 0.04);
  env->Reset(0);
  env->Step(Eigen::Vector2d::Zero());
  EXPECT_NEAR(AsMujoco(*env).data()->time, 0.04, 1e-12);
}

}  // namespace
}  // namespace mnemo::envs
