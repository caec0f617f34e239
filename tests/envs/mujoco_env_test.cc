// The MuJoCo base (envs/mujoco/mujoco_env.h): fatal MuJoCo errors, shared and private models.
#include "envs/mujoco/mujoco_env.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "envs/registry.h"

namespace mnemo::envs {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// MuJoCo's fatal errors (here: its stack, 290 entries, enough to compile but not to simulate,
// runs out once the foot touches the floor) throw SimulationError
// instead of exiting the process, and a fresh env still works afterwards.
TEST(MujocoEnv, MujocoFatalErrorsThrowInsteadOfExiting) {
  std::string xml = ReadFile(MujocoAssetsDir() + "/hopper.xml");
  const std::string anchor = "<option ";
  ASSERT_NE(xml.find(anchor), std::string::npos);
  xml.insert(xml.find(anchor), "<size nstack=\"290\"/>\n  ");
  const std::string path = ::testing::TempDir() + "hopper_tiny_stack.xml";
  std::ofstream(path) << xml;
  auto env = MakeUnlimited("Hopper-v5", {{"xml_file", path}});
  bool threw = false;
  try {
    env->Reset(0);
    for (int t = 0; t < 40; ++t) env->Step(Eigen::VectorXd::Zero(3));  // contacts from t ≈ 0.09 s
  } catch (const SimulationError& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find("MuJoCo error"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(threw);
  auto healthy = MakeUnlimited("Hopper-v4");
  healthy->Reset(0);
  EXPECT_NO_THROW(healthy->Step(Eigen::VectorXd::Zero(3)));
}

TEST(MujocoEnv, CopiesShareTheCompiledModelUntilOneAsksForItsOwn) {
  auto a = MakeUnlimited("Hopper-v4"), b = MakeUnlimited("Hopper-v4");
  auto& ma = dynamic_cast<MujocoEnv&>(*a);
  auto& mb = dynamic_cast<MujocoEnv&>(*b);
  EXPECT_EQ(ma.model(), mb.model());
  mjModel* own = ma.MutableModel();
  EXPECT_NE(ma.model(), mb.model());
  own->opt.timestep = 0.001;
  EXPECT_EQ(mb.model()->opt.timestep, 0.002);  // the other copy is unaffected
  EXPECT_DOUBLE_EQ(ma.dt(), 0.004);
}

TEST(MujocoEnv, SetStateKeepsQposAsWritten) {
  auto env = MakeUnlimited("Ant-v4");
  auto& m = dynamic_cast<MujocoEnv&>(*env);
  env->Reset(0);
  Eigen::VectorXd q = m.qpos();
  q.segment(3, 4) << 1.2, 0.1, -0.1, 0.05;  // not a unit quaternion
  m.SetState(q, m.qvel());
  EXPECT_EQ(m.qpos(), q);
  EXPECT_THROW(m.SetState(q.head(3), m.qvel()), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::envs
