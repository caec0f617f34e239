// Ant-v4 / Ant-v5 against specs/gymnasium-envs.md §5 (semantics), §13.4 (compiled model), §17.1,
// §18 (rollout).
#include "envs/mujoco/ant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;

Ant& AsAnt(Env& env) {
  return dynamic_cast<Ant&>(env.Unwrapped());
}

Eigen::VectorXd AntRandomAction(Rng& rng, double bound = 1.0) {
  return testing::RandomAction(rng, 8, bound);
}

// Σ cfrc_ext² over all bodies and the clipped version, straight from mjData.
Eigen::VectorXd RawCfrcExt(const MujocoEnv& env) {
  return Eigen::Map<const Eigen::VectorXd>(env.data()->cfrc_ext, 6 * env.model()->nbody);
}

TEST(Ant, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Ant-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 15);
  EXPECT_EQ(m->nv, 14);
  EXPECT_EQ(m->nu, 8);
  EXPECT_EQ(m->nbody, 14);
  EXPECT_EQ(m->njnt, 9);
  EXPECT_EQ(m->ngeom, 14);
  EXPECT_EQ(m->nsite, 0);
  EXPECT_EQ(m->ntendon, 0);
  EXPECT_EQ(m->na, 0);
  EXPECT_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.iterations, 100);
  EXPECT_EQ(m->opt.tolerance, 1e-8);
  EXPECT_EQ(m->opt.cone, mjCONE_PYRAMIDAL);
  EXPECT_EQ(m->opt.gravity[2], -9.81);

  // §13.4 bodies: torso, then per leg a hip segment, aux_i, and the unnamed lower leg.
  const char* names[] = {"world",           "torso",          "front_left_leg", "aux_1",    nullptr,
                         "front_right_leg", "aux_2",          nullptr,          "back_leg", "aux_3",
                         nullptr,           "right_back_leg", "aux_4",          nullptr};
  const int parent[] = {0, 0, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11, 12};
  const double sx[] = {1, 1, -1, -1, 1}, sy[] = {1, 1, 1, -1, -1};  // leg i: direction (sx, sy)
  double total = 0;
  for (int b = 0; b < 14; ++b) {
    total += m->body_mass[b];
    const char* name = mj_id2name(m, mjOBJ_BODY, b);
    if (names[b] == nullptr)
      EXPECT_EQ(name, nullptr) << b;
    else
      EXPECT_STREQ(name, names[b]) << b;
    EXPECT_EQ(m->body_parentid[b], parent[b]) << b;
    EXPECT_EQ(m->body_quat[4 * b], 1.0) << b;
    if (b < 2) continue;
    const int leg = (b - 2) / 3 + 1, part = (b - 2) % 3;  // 0 hip segment, 1 aux_i, 2 lower leg
    const double pos = part == 0 ? 0.0 : 0.2, com = part == 2 ? 0.2 : 0.1;
    EXPECT_NEAR(m->body_pos[3 * b], sx[leg] * pos, 5e-5) << b;
    EXPECT_NEAR(m->body_pos[3 * b + 1], sy[leg] * pos, 5e-5) << b;
    EXPECT_EQ(m->body_pos[3 * b + 2], 0.0) << b;
    EXPECT_NEAR(m->body_ipos[3 * b], sx[leg] * com, 5e-5) << b;
    EXPECT_NEAR(m->body_ipos[3 * b + 1], sy[leg] * com, 5e-5) << b;
    EXPECT_NEAR(m->body_ipos[3 * b + 2], 0.0, 5e-5) << b;
    if (part < 2) {
      EXPECT_NEAR(m->body_mass[b], 0.039158, 5e-7) << b;
      EXPECT_NEAR(m->body_inertia[3 * b], 0.000567966, 5e-10) << b;
      EXPECT_NEAR(m->body_inertia[3 * b + 1], 0.000567966, 5e-10) << b;
      EXPECT_NEAR(m->body_inertia[3 * b + 2], 0.000118442, 5e-10) << b;
    } else {
      EXPECT_NEAR(m->body_mass[b], 0.067592, 5e-7) << b;
      EXPECT_NEAR(m->body_inertia[3 * b], 0.00267479, 5e-9) << b;
      EXPECT_NEAR(m->body_inertia[3 * b + 1], 0.00267479, 5e-9) << b;
      EXPECT_NEAR(m->body_inertia[3 * b + 2], 0.000209432, 5e-10) << b;
    }
  }
  EXPECT_EQ(m->body_mass[0], 0.0);
  EXPECT_NEAR(m->body_mass[1], 0.327249, 5e-7);  // sphere r 0.25, density 5
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->body_inertia[3 + k], 0.00818123, 5e-9);
  EXPECT_EQ(m->body_pos[5], 0.75);
  EXPECT_NEAR(total, 0.91088, 5e-6);

  // Geoms: floor plane 40³ (conaffinity 1), torso sphere, 12 capsules (conaffinity 0); all with
  // friction (1, 0.5, 0.5), condim 3, margin 0.01 and MuJoCo's default solref / solimp.
  EXPECT_EQ(m->geom_type[0], mjGEOM_PLANE);
  EXPECT_EQ(m->geom_bodyid[0], 0);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(m->geom_size[k], 40.0);
  EXPECT_EQ(m->geom_type[1], mjGEOM_SPHERE);
  EXPECT_EQ(m->geom_size[3], 0.25);
  for (int g = 0; g < 14; ++g) {
    EXPECT_EQ(m->geom_friction[3 * g], 1.0) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 1], 0.5) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 2], 0.5) << g;
    EXPECT_EQ(m->geom_contype[g], 1) << g;
    EXPECT_EQ(m->geom_conaffinity[g], g == 0 ? 1 : 0) << g;
    EXPECT_EQ(m->geom_condim[g], 3) << g;
    EXPECT_EQ(m->geom_margin[g], 0.01) << g;
    EXPECT_EQ(m->geom_solref[2 * g], 0.02) << g;
    EXPECT_EQ(m->geom_solref[2 * g + 1], 1.0) << g;
    EXPECT_EQ(m->geom_solimp[5 * g], 0.9) << g;
    EXPECT_EQ(m->geom_solimp[5 * g + 1], 0.95) << g;
    EXPECT_EQ(m->geom_solimp[5 * g + 2], 0.001) << g;
    if (g < 2) continue;
    EXPECT_EQ(m->geom_type[g], mjGEOM_CAPSULE) << g;
    EXPECT_EQ(m->geom_bodyid[g], g) << g;
    EXPECT_EQ(m->geom_size[3 * g], 0.08) << g;
    EXPECT_NEAR(m->geom_size[3 * g + 1], (g - 2) % 3 == 2 ? 0.282843 : 0.141421, 5e-7) << g;
  }

  // Joints: the free root (unlimited, no damping / armature), then hip_i / ankle_i per leg.
  EXPECT_EQ(m->jnt_type[0], mjJNT_FREE);
  EXPECT_EQ(m->jnt_bodyid[0], 1);
  EXPECT_EQ(m->jnt_limited[0], 0);
  EXPECT_EQ(m->jnt_margin[0], 0.01);
  for (int d = 0; d < 6; ++d) {
    EXPECT_EQ(m->dof_damping[d], 0.0);
    EXPECT_EQ(m->dof_armature[d], 0.0);
  }
  const double ankle_axis_x[] = {0, -1, 1, -1, 1};   // (∓1, 1, 0)/√2
  const double ankle_low[] = {0, 30, -70, -70, 30};  // degrees
  for (int leg = 1; leg <= 4; ++leg) {
    const int hip = 2 * leg - 1, ankle = 2 * leg;
    EXPECT_STREQ(mj_id2name(m, mjOBJ_JOINT, hip), ("hip_" + std::to_string(leg)).c_str());
    EXPECT_STREQ(mj_id2name(m, mjOBJ_JOINT, ankle), ("ankle_" + std::to_string(leg)).c_str());
    EXPECT_EQ(m->jnt_bodyid[hip], 3 * leg);
    EXPECT_EQ(m->jnt_bodyid[ankle], 3 * leg + 1);
    EXPECT_EQ(m->jnt_qposadr[hip], 5 + 2 * leg);
    EXPECT_EQ(m->jnt_qposadr[ankle], 6 + 2 * leg);
    EXPECT_EQ(m->jnt_dofadr[hip], 4 + 2 * leg);
    EXPECT_EQ(m->jnt_dofadr[ankle], 5 + 2 * leg);
    EXPECT_EQ(m->jnt_type[hip], mjJNT_HINGE);
    EXPECT_EQ(m->jnt_type[ankle], mjJNT_HINGE);
    EXPECT_EQ(m->jnt_axis[3 * hip + 2], 1.0);
    EXPECT_NEAR(m->jnt_axis[3 * ankle], ankle_axis_x[leg] * 0.7071, 5e-5);
    EXPECT_NEAR(m->jnt_axis[3 * ankle + 1], 0.7071, 5e-5);
    EXPECT_EQ(m->jnt_axis[3 * ankle + 2], 0.0);
    EXPECT_EQ(m->jnt_limited[hip], 1);
    EXPECT_EQ(m->jnt_limited[ankle], 1);
    EXPECT_NEAR(m->jnt_range[2 * hip], -0.523599, 5e-7);
    EXPECT_NEAR(m->jnt_range[2 * hip + 1], 0.523599, 5e-7);
    EXPECT_NEAR(m->jnt_range[2 * ankle], ankle_low[leg] * M_PI / 180, 1e-12);
    EXPECT_NEAR(m->jnt_range[2 * ankle + 1], (ankle_low[leg] + 40) * M_PI / 180, 1e-12);
    for (const int j : {hip, ankle}) {
      EXPECT_EQ(m->dof_damping[m->jnt_dofadr[j]], 1.0);
      EXPECT_EQ(m->dof_armature[m->jnt_dofadr[j]], 1.0);
      EXPECT_EQ(m->jnt_stiffness[j], 0.0);
    }
  }
  EXPECT_NEAR(m->jnt_range[2 * 2 + 1], 1.22173, 5e-6);  // ankle_1 70°, as printed
  Eigen::VectorXd qpos0 = Eigen::VectorXd::Zero(15);
  qpos0(2) = 0.75;
  qpos0(3) = 1.0;
  EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(m->qpos0, 15), qpos0);

  // Actuators: gear 150, ctrlrange ±1, in the order hip_4, ankle_4, hip_1, …, ankle_3.
  const std::vector<std::string> joint_of = {"hip_4", "ankle_4", "hip_1", "ankle_1",
                                             "hip_2", "ankle_2", "hip_3", "ankle_3"};
  for (int a = 0; a < 8; ++a) {
    EXPECT_EQ(m->actuator_trntype[a], mjTRN_JOINT) << a;
    EXPECT_EQ(mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * a]), joint_of[a]) << a;
    EXPECT_EQ(m->actuator_gear[6 * a], 150.0) << a;
    EXPECT_EQ(m->actuator_ctrllimited[a], 1) << a;
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0) << a;
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0) << a;
    EXPECT_EQ(m->actuator_biastype[a], mjBIAS_NONE) << a;
    EXPECT_EQ(m->actuator_dyntype[a], mjDYN_NONE) << a;
  }
}

// Action k drives exactly the dof of the k-th actuator's joint: qfrc_actuator = 150 · a there.
TEST(Ant, ActionIndexDrivesItsJointOnly) {
  const int dof_of_action[] = {12, 13, 6, 7, 8, 9, 10, 11};  // hip_4 ankle_4 hip_1 … ankle_3
  auto env = MakeUnlimited("Ant-v4");
  MujocoEnv& m = AsMujoco(*env);
  for (int k = 0; k < 8; ++k) {
    env->Reset(3);
    Eigen::VectorXd a = Eigen::VectorXd::Zero(8);
    a(k) = 0.4;
    env->Step(a);
    for (int d = 0; d < 14; ++d)
      EXPECT_EQ(m.data()->qfrc_actuator[d], d == dof_of_action[k] ? 60.0 : 0.0)
          << "action " << k << " dof " << d;
  }
}

// Unlike Hopper, MuJoCo 2.2.2's default (warm-started Newton) solver reproduces the spec's
// rollout to every printed digit; no solver change is needed.
TEST(Ant, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout(
      {"Ant-v4",
       {{"reset_noise_scale", 0.0}},
       {-0.000000, -0.000000, 0.554067, 1.000000, -0.000000, 0.000000, 0.000000, 0.000000, 0.962776,
        -0.000000, -0.962776, -0.000000, -0.962776, 0.000000, 0.962776},
       {-0.000000, -0.000000, -0.010598, 0.000000, -0.000000, 0.000000, 0.000000, -0.028613,
        -0.000000, 0.028613, -0.000000, 0.028613, 0.000000, -0.028613},
       34.9282,
       5e-5,
       4});
}

TEST(Ant, SpacesAndTiming) {
  testing::ExpectMujocoSpaces("Ant-v4", {27, 8, -1.0, 1.0, 0.05});
  EXPECT_EQ(AsMujoco(*Make("Ant-v4")).frame_skip(), 5);
  const auto dims = [](const std::string& id, const Options& options) {
    auto e = Make(id, options);
    const int space = e->observation_space().dim();
    EXPECT_EQ(e->Reset(0).size(), space) << id;
    EXPECT_EQ(e->Step(Eigen::VectorXd::Zero(8)).observation.size(), space) << id;
    return space;
  };
  const std::string x = "exclude_current_positions_from_observation";
  EXPECT_EQ(dims("Ant-v4", {}), 27);
  EXPECT_EQ(dims("Ant-v4", {{x, false}}), 29);
  EXPECT_EQ(dims("Ant-v4", {{"use_contact_forces", true}}), 111);
  EXPECT_EQ(dims("Ant-v4", {{"use_contact_forces", true}, {x, false}}), 113);
  EXPECT_EQ(dims("Ant-v5", {}), 105);
  EXPECT_EQ(dims("Ant-v5", {{x, false}}), 107);
  EXPECT_EQ(dims("Ant-v5", {{"include_cfrc_ext_in_observation", false}}), 27);
  auto v5 = Make("Ant-v5", {{"frame_skip", 2.0}});
  EXPECT_DOUBLE_EQ(v5->dt(), 0.02);
}

TEST(Ant, ObservationIsQposWithoutXyThenQvel) {
  auto env = MakeUnlimited("Ant-v4");
  Ant& ant = AsAnt(*env);
  Eigen::VectorXd obs = env->Reset(1);
  EXPECT_EQ(obs.head(13), ant.qpos().tail(13));
  EXPECT_EQ(obs.tail(14), ant.qvel());
  Rng rng(2);
  obs = env->Step(AntRandomAction(rng)).observation;
  EXPECT_EQ(obs.head(13), ant.qpos().tail(13));
  EXPECT_EQ(obs.tail(14), ant.qvel());  // unclipped
  auto with_xy = MakeUnlimited("Ant-v4", {{"exclude_current_positions_from_observation", false}});
  obs = with_xy->Reset(1);
  EXPECT_EQ(obs.head(15), AsAnt(*with_xy).qpos());
  EXPECT_EQ(obs.tail(14), AsAnt(*with_xy).qvel());
}

// Steps a random policy until the contact forces include entries beyond the clip range; returns
// that step.
StepResult StepUntilStrongContacts(Env& env, Rng& rng) {
  MujocoEnv& m = AsMujoco(env);
  for (int t = 0; t < 200; ++t) {
    StepResult r = env.Step(AntRandomAction(rng));
    if (m.data()->ncon > 0 && RawCfrcExt(m).cwiseAbs().maxCoeff() > 1.5) return r;
  }
  ADD_FAILURE() << "no contact force beyond the clip range in 200 steps";
  return {};
}

TEST(Ant, ContactForcesAreClippedCfrcExtOfAllBodiesInV4AndWithoutTheWorldInV5) {
  for (const std::string id : {"Ant-v4", "Ant-v5"}) {
    const bool v5 = id == "Ant-v5";
    auto env = MakeUnlimited(id, v5 ? Options{} : Options{{"use_contact_forces", true}});
    Ant& ant = AsAnt(*env);
    env->Reset(4);
    Rng rng(5);
    const StepResult r = StepUntilStrongContacts(*env, rng);
    const Eigen::VectorXd raw = RawCfrcExt(ant);
    const Eigen::VectorXd clipped = raw.cwiseMax(-1.0).cwiseMin(1.0);
    EXPECT_EQ(ant.ContactForces(), clipped);
    EXPECT_EQ(raw.head(6), Eigen::VectorXd::Zero(6)) << id << ": the world row is always 0";
    const int n = v5 ? 78 : 84;
    ASSERT_EQ(r.observation.size(), 27 + n);
    EXPECT_EQ(r.observation.head(13), ant.qpos().tail(13));
    EXPECT_EQ(r.observation.segment(13, 14), ant.qvel());
    EXPECT_EQ(r.observation.tail(n), clipped.tail(n)) << id;
    EXPECT_GT(raw.cwiseAbs().maxCoeff(), 1.0) << "clipping is exercised";
    EXPECT_EQ(r.observation.tail(n).cwiseAbs().maxCoeff(), 1.0);
  }
}

TEST(Ant, ContactForceRangeSetsTheClipBounds) {
  auto env = MakeUnlimited(
      "Ant-v4", {{"use_contact_forces", true}, {"contact_force_range", Range{-0.25, 0.5}}});
  Ant& ant = AsAnt(*env);
  env->Reset(4);
  Rng rng(5);
  const StepResult r = StepUntilStrongContacts(*env, rng);
  const Eigen::VectorXd clipped = RawCfrcExt(ant).cwiseMax(-0.25).cwiseMin(0.5);
  EXPECT_EQ(r.observation.tail(84), clipped);
  EXPECT_EQ(r.observation.tail(84).maxCoeff(), 0.5);
  EXPECT_EQ(r.observation.tail(84).minCoeff(), -0.25);
  EXPECT_NEAR(r.info.at("reward_contact"), -5e-4 * clipped.squaredNorm(), 1e-15);
}

TEST(Ant, FirstObservationAfterResetHasZeroContactForces) {
  for (const std::string id : {"Ant-v4", "Ant-v5"}) {
    auto env =
        MakeUnlimited(id, id == "Ant-v4" ? Options{{"use_contact_forces", true}} : Options{});
    const int n = id == "Ant-v4" ? 84 : 78;
    env->Reset(6);
    Rng rng(7);
    const StepResult r = StepUntilStrongContacts(*env, rng);
    ASSERT_EQ(r.observation.size(), 27 + n);
    EXPECT_EQ(r.observation.tail(n).cwiseAbs().maxCoeff(), 1.0);
    const Eigen::VectorXd first = env->Reset();
    EXPECT_EQ(first.tail(n), Eigen::VectorXd::Zero(n)) << id;
    EXPECT_EQ(AsMujoco(*env).data()->qfrc_actuator[6], 0.0);
  }
}

TEST(Ant, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("Ant-v4", {"reward_forward", "reward_survive", "reward_ctrl"});
  testing::ExpectRewardTermsAddUp(
      "Ant-v4", {"reward_forward", "reward_survive", "reward_ctrl", "reward_contact"},
      {{"use_contact_forces", true}});
  testing::ExpectRewardTermsAddUp(
      "Ant-v5", {"reward_forward", "reward_survive", "reward_ctrl", "reward_contact"});
  auto env = Make("Ant-v4");
  env->Reset(0);
  EXPECT_EQ(env->Step(Eigen::VectorXd::Zero(8)).info.count("reward_contact"), 0u)
      << "v4 without contact forces has no contact cost";
}

// Each term's formula, on raw actions up to ±1.5 (costs see the unclipped action).
TEST(Ant, RewardTermsFollowTheirFormulas) {
  struct Case {
    std::string id;
    Options options;
    bool contact;
  };
  for (const Case& c :
       {Case{"Ant-v4", {}, false}, Case{"Ant-v4", {{"use_contact_forces", true}}, true},
        Case{"Ant-v5", {}, true}}) {
    auto env = MakeUnlimited(c.id, c.options);
    Ant& ant = AsAnt(*env);
    env->Reset(8);
    Rng rng(9);
    bool saw_contact_cost = false;
    for (int t = 0; t < 100; ++t) {
      const Eigen::VectorXd a = AntRandomAction(rng, 1.5);
      const double x_before = ant.data()->xpos[3], y_before = ant.data()->xpos[4];
      const StepResult r = env->Step(a);
      const double x_after = ant.data()->xpos[3], y_after = ant.data()->xpos[4];
      EXPECT_EQ(r.info.at("x_velocity"), (x_after - x_before) / 0.05);
      EXPECT_EQ(r.info.at("y_velocity"), (y_after - y_before) / 0.05);
      EXPECT_EQ(r.info.at("reward_forward"), r.info.at("x_velocity"));
      EXPECT_EQ(r.info.at("reward_survive"), 1.0);
      EXPECT_NEAR(r.info.at("reward_ctrl"), -0.5 * a.squaredNorm(), 1e-14);
      if (c.contact) {
        const double cost = 5e-4 * RawCfrcExt(ant).cwiseMax(-1.0).cwiseMin(1.0).squaredNorm();
        EXPECT_NEAR(r.info.at("reward_contact"), -cost, 1e-15);
        saw_contact_cost |= cost > 0;
      }
      if (c.id == "Ant-v4") {
        EXPECT_EQ(r.info.at("x_position"), x_after);
        EXPECT_EQ(r.info.at("y_position"), y_after);
        EXPECT_EQ(r.info.at("distance_from_origin"),
                  std::sqrt(x_after * x_after + y_after * y_after));
        EXPECT_EQ(r.info.at("forward_reward"), r.info.at("reward_forward"));
      } else {
        EXPECT_EQ(r.info.at("x_position"), ant.qpos()(0));
        EXPECT_EQ(r.info.at("y_position"), ant.qpos()(1));
      }
      ASSERT_FALSE(r.terminated);
    }
    EXPECT_EQ(saw_contact_cost, c.contact) << c.id;
  }
}

// Gymnasium reads the torso's xpos right after the step loop + mj_rnePostConstraint: the position
// of the last internal RK4 evaluation, not of the final qpos (which a fresh mj_forward would give).
TEST(Ant, ForwardRewardUsesTheStaleTorsoXpos) {
  auto env = MakeUnlimited("Ant-v4");
  Ant& ant = AsAnt(*env);
  env->Reset(10);
  Rng rng(11);
  mjData* fresh = mj_makeData(ant.model());
  double fresh_before = ant.qpos()(0);  // the reset ran mj_forward: fresh and stale agree here
  EXPECT_EQ(ant.data()->xpos[3], fresh_before);
  int differing = 0;
  for (int t = 0; t < 20; ++t) {
    const double stale_before = ant.data()->xpos[3];
    const StepResult r = env->Step(AntRandomAction(rng));
    mj_copyData(fresh, ant.model(), ant.data());
    mj_forward(ant.model(), fresh);
    const double fresh_after = fresh->xpos[3];
    EXPECT_EQ(fresh_after, ant.qpos()(0));  // torso frame = free-joint position
    EXPECT_EQ(r.info.at("reward_forward"), (ant.data()->xpos[3] - stale_before) / 0.05);
    if (ant.data()->xpos[3] != fresh_after) ++differing;
    const double fresh_velocity = (fresh_after - fresh_before) / 0.05;
    if (std::abs(r.info.at("reward_forward") - fresh_velocity) > 1e-9) ++differing;
    fresh_before = fresh_after;
  }
  mj_deleteData(fresh);
  EXPECT_EQ(differing, 40) << "the stale and the fresh positions differ on every step";
}

TEST(Ant, HealthyZRangeIsInclusiveAndTheWholeStateMustBeFinite) {
  auto env = MakeUnlimited("Ant-v4", {{"reset_noise_scale", 0.0}});
  Ant& ant = AsAnt(*env);
  env->Reset(0);
  const auto healthy_with = testing::HealthyWith(ant);
  EXPECT_TRUE(healthy_with(2, 0.75));
  EXPECT_TRUE(healthy_with(2, 0.2));  // inclusive
  EXPECT_FALSE(healthy_with(2, std::nextafter(0.2, 0.0)));
  EXPECT_TRUE(healthy_with(2, 1.0));  // inclusive
  EXPECT_FALSE(healthy_with(2, std::nextafter(1.0, 2.0)));
  // No bound on the other entries (unlike Hopper's ±100), only finiteness — x and y included.
  EXPECT_TRUE(healthy_with(0, 1e6));
  EXPECT_TRUE(healthy_with(15 + 13, -1e6));
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  EXPECT_FALSE(healthy_with(0, inf));
  EXPECT_FALSE(healthy_with(1, nan));
  EXPECT_FALSE(healthy_with(5, -inf));
  EXPECT_FALSE(healthy_with(14, nan));
  EXPECT_FALSE(healthy_with(15 + 0, nan));
  EXPECT_FALSE(healthy_with(15 + 13, inf));
  auto wide = MakeUnlimited("Ant-v4", {{"healthy_z_range", Range{-inf, inf}}});
  Ant& w = AsAnt(*wide);
  wide->Reset(0);
  Eigen::VectorXd q = w.qpos();
  q(2) = -50.0;
  w.SetState(q, w.qvel());
  EXPECT_TRUE(w.IsHealthy());
  q(7) = nan;
  w.SetState(q, w.qvel());
  EXPECT_FALSE(w.IsHealthy()) << "a non-finite state is unhealthy whatever the z range";
}

TEST(Ant, TerminationFollowsHealthAndTheSurviveRewardFollowsTheVersion) {
  struct Case {
    std::string id;
    bool terminate;
    double survive;
  };
  // Torso lifted to z = 1.5 at rest: after one step (it falls < 2 cm) it is still above 1.0.
  for (const Case& c : {Case{"Ant-v4", true, 1.0}, Case{"Ant-v4", false, 0.0},
                        Case{"Ant-v5", true, 0.0}, Case{"Ant-v5", false, 0.0}}) {
    auto env = MakeUnlimited(c.id, {{"terminate_when_unhealthy", c.terminate}});
    Ant& ant = AsAnt(*env);
    env->Reset(0);
    Eigen::VectorXd q = ant.qpos();
    q(2) = 1.5;
    ant.SetState(q, Eigen::VectorXd::Zero(14));
    const StepResult r = env->Step(Eigen::VectorXd::Zero(8));
    ASSERT_GT(ant.qpos()(2), 1.0);
    EXPECT_FALSE(ant.IsHealthy());
    EXPECT_EQ(r.terminated, c.terminate) << c.id;
    EXPECT_EQ(r.info.at("reward_survive"), c.survive) << c.id << " " << c.terminate;
    // Back in range: healthy again, survive paid in both versions.
    q(2) = 0.6;
    ant.SetState(q, Eigen::VectorXd::Zero(14));
    const StepResult h = env->Step(Eigen::VectorXd::Zero(8));
    EXPECT_FALSE(h.terminated);
    EXPECT_EQ(h.info.at("reward_survive"), 1.0);
  }
  auto custom =
      MakeUnlimited("Ant-v4", {{"healthy_reward", 2.5}, {"healthy_z_range", Range{0.2, 0.5}}});
  custom->Reset(0);  // z = 0.75 ± 0.1 is above 0.5
  const StepResult r = custom->Step(Eigen::VectorXd::Zero(8));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.at("reward_survive"), 2.5);
}

TEST(Ant, ResetNoiseIsUniformOnQposAndGaussianOnQvel) {
  double max_norm_error = 0;
  testing::ExpectResetNoise("Ant-v4", {}, 0.1, testing::Noise::kNormal, 0.1, 4000,
                            [&](MujocoEnv& ant, const Eigen::VectorXd& obs) {
                              // The first observation holds the noisy, un-normalised quaternion.
                              ASSERT_EQ(obs.segment(1, 4), ant.qpos().segment(3, 4));
                              max_norm_error = std::max(
                                  max_norm_error, std::abs(ant.qpos().segment(3, 4).norm() - 1.0));
                            });
  EXPECT_GT(max_norm_error, 0.05);
}

// MuJoCo 2.2.2's mj_forward normalises a free joint's quaternion in qpos in place (the reason
// Ant::ResetModel writes the noisy one back); the first integration then normalises it for good.
TEST(Ant, ResetKeepsTheNoisyQuaternionWhileKinematicsUseItsNormalisation) {
  auto env = MakeUnlimited("Ant-v4");
  Ant& ant = AsAnt(*env);
  const Eigen::VectorXd first = env->Reset(12);
  const Eigen::VectorXd noisy = ant.qpos();
  ASSERT_GT(std::abs(noisy.segment(3, 4).norm() - 1.0), 1e-4);
  EXPECT_EQ(first.segment(1, 4), noisy.segment(3, 4));
  // The kinematics are those of the normalised orientation: torso xquat = q / |q|.
  const Eigen::Vector4d unit = noisy.segment(3, 4).normalized();
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(ant.data()->xquat[4 + k], unit(k), 1e-15) << k;
  ant.SetState(noisy, ant.qvel());  // set_state leaves qpos as written (MuJoCo 2.2.2 would not)
  EXPECT_EQ(ant.qpos(), noisy);
  env->Reset(12);
  env->Step(Eigen::VectorXd::Zero(8));
  EXPECT_NEAR(ant.qpos().segment(3, 4).norm(), 1.0, 1e-12);
}

TEST(Ant, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Ant-v4");
  testing::ExpectDeterministic("Ant-v4", {{"use_contact_forces", true}});
  testing::ExpectDeterministic("Ant-v5");
}

TEST(Ant, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Ant-v4");
  testing::ExpectBadActionsLeaveStateUntouched("Ant-v5");
}

TEST(Ant, V5OptionsWeightTheForwardRewardAndPickTheMainBody) {
  auto env = MakeUnlimited(
      "Ant-v5", {{"forward_reward_weight", 2.0}, {"main_body", 4.0}, {"contact_cost_weight", 0.0}});
  Ant& ant = AsAnt(*env);
  env->Reset(13);
  Rng rng(14);
  for (int t = 0; t < 10; ++t) {
    const double x_before = ant.data()->xpos[3 * 4];
    const StepResult r = env->Step(AntRandomAction(rng));
    const double x_velocity = (ant.data()->xpos[3 * 4] - x_before) / 0.05;  // front-left foot
    EXPECT_EQ(r.info.at("x_velocity"), x_velocity);
    EXPECT_EQ(r.info.at("reward_forward"), 2.0 * x_velocity);
    EXPECT_EQ(r.info.at("reward_contact"), 0.0);
  }
}

TEST(Ant, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Ant-v4", "ctrl_cost", "ctrl_cost_weight", 0.1);
  // v4 has no v5 arguments, v5 no use_contact_forces.
  testing::ExpectOptionRejected("Ant-v4", {{"frame_skip", 5.0}}, "frame_skip");
  testing::ExpectOptionRejected("Ant-v4", {{"forward_reward_weight", 1.0}},
                                "forward_reward_weight");
  testing::ExpectOptionRejected("Ant-v4", {{"main_body", 1.0}}, "main_body");
  testing::ExpectOptionRejected("Ant-v4", {{"include_cfrc_ext_in_observation", true}},
                                "include_cfrc_ext_in_observation");
  testing::ExpectOptionRejected("Ant-v5", {{"use_contact_forces", true}}, "use_contact_forces");
  // Wrong kinds and bad values.
  testing::ExpectOptionRejected("Ant-v4", {{"use_contact_forces", 1.0}}, "use_contact_forces");
  testing::ExpectOptionRejected("Ant-v4", {{"healthy_z_range", 0.2}}, "healthy_z_range");
  testing::ExpectOptionRejected("Ant-v4", {{"reset_noise_scale", -1.0}}, "reset_noise_scale");
  testing::ExpectOptionRejected("Ant-v4", {{"contact_force_range", Range{1.0, -1.0}}},
                                "contact_force_range");
  testing::ExpectOptionRejected("Ant-v5", {{"main_body", 14.0}}, "main_body");
  testing::ExpectOptionRejected("Ant-v5", {{"main_body", 1.5}}, "main_body");
  testing::ExpectOptionRejected("Ant-v5", {{"frame_skip", 0.0}}, "frame_skip");
  testing::ExpectOptionRejected("Ant-v4", {{"xml_file", std::string("no_such_ant.xml")}},
                                "no_such_ant.xml");
  // xml_file is a v4 argument of Ant (unlike Hopper-v4).
  EXPECT_EQ(Make("Ant-v4", {{"xml_file", std::string("ant.xml")}})->Reset(0).size(), 27);
}

TEST(Ant, TimeLimitTruncatesAtOneThousandSteps) {
  testing::ExpectTruncatesAt("Ant-v4", 1000, {{"terminate_when_unhealthy", false}});
  testing::ExpectRegistered("Ant-v4", 1000, 6000.0, "mujoco");
  EXPECT_EQ(FindEnv("Ant-v5").max_episode_steps, 1000);
}

}  // namespace
}  // namespace mnemo::envs
