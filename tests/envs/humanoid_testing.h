// Shared checks of humanoid_test.cc and humanoid_standup_test.cc: the compiled humanoid models
// against specs/gymnasium-envs.md §13.9 / §13.10, which share every joint, actuator, mass and
// compiled geom size and differ in body placement (and left_hip_y's lower limit).
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cmath>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "core/rng.h"
#include "envs/mujoco/mujoco_env.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs::testing {

// Tolerances from how §13 prints its numbers: "%.4f" positions and axes, 6 significant digits for
// masses, inertias, sizes and radians.
inline double SixDigits(double x) {
  return 5e-6 * std::abs(x) + 1e-12;
}
constexpr double kFourDecimals = 5e-5 + 1e-12;

struct HumanoidBodyRow {
  const char* name;
  int parent;
  double pos[3];
  double quat[4];
  double mass;
  double inertia[3];
  double ipos[3];
};

// The body table: the world, then `torso_to_left_foot` (bodies 1–9, placed differently by the two
// files), then the four arm bodies (10–13), which §13.9 and §13.10 print alike.
inline std::vector<HumanoidBodyRow> HumanoidBodies(
    std::initializer_list<HumanoidBodyRow> torso_to_left_foot) {
  std::vector<HumanoidBodyRow> rows = {
      {"world", 0, {0, 0, 0}, {1, 0, 0, 0}, 0, {0, 0, 0}, {0, 0, 0}}};
  rows.insert(rows.end(), torso_to_left_foot);
  rows.insert(rows.end(), {{"right_upper_arm",
                            1,
                            {0, -0.17, 0.06},
                            {1, 0, 0, 0},
                            1.66108,
                            {0.0159055, 0.0159055, 0.00128597},
                            {0.08, -0.08, -0.08}},
                           {"right_lower_arm",
                            10,
                            {0.18, -0.18, -0.18},
                            {1, 0, 0, 0},
                            1.22954,
                            {0.0136672, 0.0136672, 0.000621561},
                            {0.1096, 0.1096, 0.1096}},
                           {"left_upper_arm",
                            1,
                            {0, 0.17, 0.06},
                            {1, 0, 0, 0},
                            1.66108,
                            {0.0159055, 0.0159055, 0.00128597},
                            {0.08, 0.08, -0.08}},
                           {"left_lower_arm",
                            12,
                            {0.18, 0.18, -0.18},
                            {1, 0, 0, 0},
                            1.22954,
                            {0.0136672, 0.0136672, 0.000621561},
                            {0.1096, -0.1096, 0.1096}}});
  return rows;
}

// A geom as §13 writes it: `fromto` for capsules (pos = its midpoint, z axis along it), `pos` for
// spheres (and the plane), then the compiled size.
struct HumanoidGeomRow {
  const char* name;
  int body;
  int type;
  std::vector<double> written;  // fromto (6) or pos (3)
  double size[3];
};

// The geom table: `floor_to_left_foot` (geoms 0–11), then the six arm geoms (12–17), which §13.9
// and §13.10 print alike.
inline std::vector<HumanoidGeomRow> HumanoidGeoms(
    std::initializer_list<HumanoidGeomRow> floor_to_left_foot) {
  std::vector<HumanoidGeomRow> rows = floor_to_left_foot;
  rows.insert(
      rows.end(),
      {{"right_uarm1", 10, mjGEOM_CAPSULE, {0, 0, 0, 0.16, -0.16, -0.16}, {0.04, 0.138564, 0}},
       {"right_larm",
        11,
        mjGEOM_CAPSULE,
        {0.01, 0.01, 0.01, 0.17, 0.17, 0.17},
        {0.031, 0.138564, 0}},
       {"right_hand", 11, mjGEOM_SPHERE, {0.18, 0.18, 0.18}, {0.04, 0, 0}},
       {"left_uarm1", 12, mjGEOM_CAPSULE, {0, 0, 0, 0.16, 0.16, -0.16}, {0.04, 0.138564, 0}},
       {"left_larm",
        13,
        mjGEOM_CAPSULE,
        {0.01, -0.01, 0.01, 0.17, -0.17, 0.17},
        {0.031, 0.138564, 0}},
       {"left_hand", 13, mjGEOM_SPHERE, {0.18, -0.18, 0.18}, {0.04, 0, 0}}});
  return rows;
}

struct HumanoidJointRow {
  const char* name;
  int body, qposadr, dofadr;
  double axis[3];
  double pos[3];
  double range[2];
  double damping, armature, stiffness;
};

// §13.9 and §13.10 joint table (the hinges; the free root joint is checked separately).
// `left_hip_y_low` is −1.91986 (humanoid.xml, −110°) or −2.0944 (humanoidstandup.xml, −120°).
inline std::vector<HumanoidJointRow> HumanoidHinges(double left_hip_y_low) {
  return {
      {"abdomen_z", 2, 7, 6, {0, 0, 1}, {0, 0, 0.065}, {-0.785398, 0.785398}, 5, 0.02, 20},
      {"abdomen_y", 2, 8, 7, {0, 1, 0}, {0, 0, 0.065}, {-1.309, 0.523599}, 5, 0.02, 10},
      {"abdomen_x", 3, 9, 8, {1, 0, 0}, {0, 0, 0.1}, {-0.610865, 0.610865}, 5, 0.02, 10},
      {"right_hip_x", 4, 10, 9, {1, 0, 0}, {0, 0, 0}, {-0.436332, 0.0872665}, 5, 0.01, 10},
      {"right_hip_z", 4, 11, 10, {0, 0, 1}, {0, 0, 0}, {-1.0472, 0.610865}, 5, 0.01, 10},
      {"right_hip_y", 4, 12, 11, {0, 1, 0}, {0, 0, 0}, {-1.91986, 0.349066}, 5, 0.008, 20},
      {"right_knee", 5, 13, 12, {0, -1, 0}, {0, 0, 0.02}, {-2.79253, -0.0349066}, 1, 0.006, 0},
      {"left_hip_x", 7, 14, 13, {-1, 0, 0}, {0, 0, 0}, {-0.436332, 0.0872665}, 5, 0.01, 10},
      {"left_hip_z", 7, 15, 14, {0, 0, -1}, {0, 0, 0}, {-1.0472, 0.610865}, 5, 0.01, 10},
      {"left_hip_y", 7, 16, 15, {0, 1, 0}, {0, 0, 0}, {left_hip_y_low, 0.349066}, 5, 0.01, 20},
      {"left_knee", 8, 17, 16, {0, -1, 0}, {0, 0, 0.02}, {-2.79253, -0.0349066}, 1, 0.006, 1},
      {"right_shoulder1",
       10,
       18,
       17,
       {0.8165, 0.4082, 0.4082},
       {0, 0, 0},
       {-1.48353, 1.0472},
       1,
       0.0068,
       1},
      {"right_shoulder2",
       10,
       19,
       18,
       {0, -0.7071, 0.7071},
       {0, 0, 0},
       {-1.48353, 1.0472},
       1,
       0.0051,
       1},
      {"right_elbow",
       11,
       20,
       19,
       {0, -0.7071, 0.7071},
       {0, 0, 0},
       {-1.5708, 0.872665},
       1,
       0.0028,
       0},
      {"left_shoulder1",
       12,
       21,
       20,
       {0.8165, -0.4082, 0.4082},
       {0, 0, 0},
       {-1.0472, 1.48353},
       1,
       0.0068,
       1},
      {"left_shoulder2",
       12,
       22,
       21,
       {0, 0.7071, 0.7071},
       {0, 0, 0},
       {-1.0472, 1.48353},
       1,
       0.0051,
       1},
      {"left_elbow",
       13,
       23,
       22,
       {0, -0.7071, -0.7071},
       {0, 0, 0},
       {-1.5708, 0.872665},
       1,
       0.0028,
       0},
  };
}

// §13.9 / §13.10 actuator table: action index i drives joint kActuatorJoint[i] with kGear[i].
inline constexpr const char* kHumanoidActuatorJoints[17] = {
    "abdomen_y",      "abdomen_z",       "abdomen_x",       "right_hip_x", "right_hip_z",
    "right_hip_y",    "right_knee",      "left_hip_x",      "left_hip_z",  "left_hip_y",
    "left_knee",      "right_shoulder1", "right_shoulder2", "right_elbow", "left_shoulder1",
    "left_shoulder2", "left_elbow"};
inline constexpr double kHumanoidGears[17] = {100, 100, 100, 100, 100, 300, 200, 100, 100,
                                              300, 200, 25,  25,  25,  25,  25,  25};

inline void ExpectHumanoidModel(const mjModel* m,
                                double torso_z,
                                std::span<const HumanoidBodyRow> bodies,
                                std::span<const HumanoidGeomRow> geoms,
                                double left_hip_y_low) {
  EXPECT_EQ(m->nq, 24);
  EXPECT_EQ(m->nv, 23);
  EXPECT_EQ(m->nu, 17);
  EXPECT_EQ(m->na, 0);
  EXPECT_EQ(m->nbody, 14);
  EXPECT_EQ(m->njnt, 18);
  EXPECT_EQ(m->ngeom, 18);
  EXPECT_EQ(m->nsite, 0);
  EXPECT_EQ(m->ntendon, 2);
  EXPECT_EQ(m->nkey, 5);
  EXPECT_EQ(m->nuser_geom, 1);
  // options: timestep 0.003, RK4, PGS with 50 iterations; the rest MuJoCo's defaults (§0).
  EXPECT_EQ(m->opt.timestep, 0.003);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.solver, mjSOL_PGS);
  EXPECT_EQ(m->opt.iterations, 50);
  EXPECT_EQ(m->opt.tolerance, 1e-8);
  EXPECT_EQ(m->opt.cone, mjCONE_PYRAMIDAL);
  EXPECT_EQ(m->opt.impratio, 1.0);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  EXPECT_EQ(m->opt.disableflags, 0);

  // qpos0 = [0 0 z 1 0 … 0].
  for (int i = 0; i < m->nq; ++i)
    EXPECT_EQ(m->qpos0[i], i == 2 ? torso_z : (i == 3 ? 1.0 : 0.0)) << "qpos0[" << i << "]";

  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  EXPECT_NEAR(total, 42.116, 5e-4);
  ASSERT_EQ(bodies.size(), 14u);
  for (int b = 0; b < 14; ++b) {
    const HumanoidBodyRow& row = bodies[b];
    SCOPED_TRACE(row.name);
    EXPECT_STREQ(mj_id2name(m, mjOBJ_BODY, b), row.name);
    EXPECT_EQ(m->body_parentid[b], row.parent);
    EXPECT_NEAR(m->body_mass[b], row.mass, SixDigits(row.mass));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m->body_pos[3 * b + k], row.pos[k], kFourDecimals) << k;
      EXPECT_NEAR(m->body_inertia[3 * b + k], row.inertia[k], SixDigits(row.inertia[k])) << k;
      EXPECT_NEAR(m->body_ipos[3 * b + k], row.ipos[k], kFourDecimals) << k;
    }
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(m->body_quat[4 * b + k], row.quat[k], 5e-6) << k;
  }

  ASSERT_EQ(geoms.size(), 18u);
  for (int g = 0; g < 18; ++g) {
    const HumanoidGeomRow& row = geoms[g];
    SCOPED_TRACE(row.name);
    EXPECT_STREQ(mj_id2name(m, mjOBJ_GEOM, g), row.name);
    EXPECT_EQ(m->geom_bodyid[g], row.body);
    EXPECT_EQ(m->geom_type[g], row.type);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(m->geom_size[3 * g + k], row.size[k], SixDigits(row.size[k])) << k;
    const Eigen::Map<const Eigen::Vector3d> pos(m->geom_pos + 3 * g);
    if (row.written.size() == 6) {  // fromto: centred on the segment, z axis along it (±)
      const Eigen::Vector3d from(row.written[0], row.written[1], row.written[2]);
      const Eigen::Vector3d to(row.written[3], row.written[4], row.written[5]);
      EXPECT_LT((pos - (from + to) / 2).norm(), 1e-12);
      const Eigen::Quaterniond q(m->geom_quat[4 * g], m->geom_quat[4 * g + 1],
                                 m->geom_quat[4 * g + 2], m->geom_quat[4 * g + 3]);
      EXPECT_LT((q * Eigen::Vector3d::UnitZ()).cross((to - from).normalized()).norm(), 1e-9);
      EXPECT_NEAR(m->geom_size[3 * g + 1], (to - from).norm() / 2, 1e-12);
    } else {
      ASSERT_EQ(row.written.size(), 3u);
      EXPECT_LT((pos - Eigen::Vector3d(row.written[0], row.written[1], row.written[2])).norm(),
                1e-12);
    }
    const bool floor = g == 0;
    EXPECT_EQ(m->geom_friction[3 * g], 1.0);
    EXPECT_EQ(m->geom_friction[3 * g + 1], floor ? 0.1 : 0.005);
    EXPECT_EQ(m->geom_friction[3 * g + 2], floor ? 0.1 : 0.0001);
    EXPECT_EQ(m->geom_condim[g], floor ? 3 : 1);
    EXPECT_EQ(m->geom_contype[g], 1);
    EXPECT_EQ(m->geom_conaffinity[g], 1);
    EXPECT_EQ(m->geom_margin[g], 0.001);
    EXPECT_EQ(m->geom_solref[2 * g], 0.02);
    EXPECT_EQ(m->geom_solref[2 * g + 1], 1.0);
    EXPECT_EQ(m->geom_solimp[5 * g], 0.9);
    EXPECT_EQ(m->geom_solimp[5 * g + 1], 0.95);
    EXPECT_EQ(m->geom_solimp[5 * g + 2], 0.001);
  }

  // The root: a free joint on the torso, no damping, armature, stiffness or limit.
  EXPECT_EQ(m->jnt_type[0], mjJNT_FREE);
  EXPECT_EQ(m->jnt_bodyid[0], 1);
  EXPECT_EQ(m->jnt_limited[0], 0);
  EXPECT_EQ(m->jnt_stiffness[0], 0.0);
  for (int d = 0; d < 6; ++d) {
    EXPECT_EQ(m->dof_damping[d], 0.0) << d;
    EXPECT_EQ(m->dof_armature[d], 0.0) << d;
  }
  const std::vector<HumanoidJointRow> hinges = HumanoidHinges(left_hip_y_low);
  for (int j = 1; j < 18; ++j) {
    const HumanoidJointRow& row = hinges[j - 1];
    SCOPED_TRACE(row.name);
    EXPECT_STREQ(mj_id2name(m, mjOBJ_JOINT, j), row.name);
    EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE);
    EXPECT_EQ(m->jnt_bodyid[j], row.body);
    EXPECT_EQ(m->jnt_qposadr[j], row.qposadr);
    EXPECT_EQ(m->jnt_dofadr[j], row.dofadr);
    EXPECT_EQ(m->jnt_limited[j], 1);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m->jnt_axis[3 * j + k], row.axis[k], kFourDecimals) << k;
      EXPECT_NEAR(m->jnt_pos[3 * j + k], row.pos[k], kFourDecimals) << k;
    }
    for (int k = 0; k < 2; ++k)
      EXPECT_NEAR(m->jnt_range[2 * j + k], row.range[k], SixDigits(row.range[k])) << k;
    EXPECT_EQ(m->dof_damping[row.dofadr], row.damping);
    EXPECT_EQ(m->dof_armature[row.dofadr], row.armature);
    EXPECT_EQ(m->jnt_stiffness[j], row.stiffness);
  }

  for (int a = 0; a < 17; ++a) {
    SCOPED_TRACE(kHumanoidActuatorJoints[a]);
    EXPECT_EQ(m->actuator_trntype[a], mjTRN_JOINT);
    EXPECT_EQ(m->actuator_trnid[2 * a], mj_name2id(m, mjOBJ_JOINT, kHumanoidActuatorJoints[a]));
    EXPECT_EQ(m->actuator_gear[6 * a], kHumanoidGears[a]);
    EXPECT_EQ(m->actuator_ctrllimited[a], 1);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -0.4);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 0.4);
  }

  // Two fixed tendons, coef −1 on hip_y and +1 on the knee, without any dynamic effect.
  const char* tendons[2][3] = {{"left_hipknee", "left_hip_y", "left_knee"},
                               {"right_hipknee", "right_hip_y", "right_knee"}};
  for (int t = 0; t < 2; ++t) {
    SCOPED_TRACE(tendons[t][0]);
    EXPECT_STREQ(mj_id2name(m, mjOBJ_TENDON, t), tendons[t][0]);
    EXPECT_EQ(m->tendon_limited[t], 0);
    EXPECT_EQ(m->tendon_stiffness[t], 0.0);
    EXPECT_EQ(m->tendon_damping[t], 0.0);
    ASSERT_EQ(m->tendon_num[t], 2);
    const int w = m->tendon_adr[t];
    EXPECT_EQ(m->wrap_type[w], mjWRAP_JOINT);
    EXPECT_EQ(m->wrap_objid[w], mj_name2id(m, mjOBJ_JOINT, tendons[t][1]));
    EXPECT_EQ(m->wrap_prm[w], -1.0);
    EXPECT_EQ(m->wrap_objid[w + 1], mj_name2id(m, mjOBJ_JOINT, tendons[t][2]));
    EXPECT_EQ(m->wrap_prm[w + 1], 1.0);
  }
}

// The humanoids' random policy: 17 draws of U(−bound, bound) (the ctrlrange is ±0.4).
inline Eigen::VectorXd HumanoidRandomAction(Rng& rng, double bound = 0.4) {
  return RandomAction(rng, 17, bound);
}

// The v5 observation (348) that the v4 one (376) holds: v5 drops the world rows of cinert, cvel and
// cfrc_ext and the free joint's six actuator forces. v4: 22 qpos | 23 qvel | 140 cinert | 84 cvel |
// 23 qfrc_actuator | 84 cfrc_ext.
inline Eigen::VectorXd HumanoidV5Observation(const Eigen::VectorXd& v4) {
  Eigen::VectorXd v5(348);
  v5 << v4.segment(0, 45), v4.segment(55, 130), v4.segment(191, 78), v4.segment(275, 17),
      v4.segment(298, 78);
  return v5;
}

}  // namespace mnemo::envs::testing
