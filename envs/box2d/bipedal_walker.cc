#include "envs/box2d/bipedal_walker.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "core/float32.h"
#include "envs/box2d/box2d_math.h"
#include "envs/builtin_envs.h"
#include "envs/registry.h"

namespace mnemo::envs {

using namespace bipedal;

namespace {

constexpr std::uint16_t kTerrainCategory = 0x0001;
constexpr std::uint16_t kWalkerCategory = 0x0020;

using box2d_math::Vec;

using box2d_math::Sign;

double Clip01(double x) {
  return std::clamp(x, 0.0, 1.0);
}

// The lidar: the closest hit on a terrain fixture (category bit 1); others are ignored.
class LidarCallback : public b2RayCastCallback {
 public:
  float ReportFixture(b2Fixture* fixture,
                      const b2Vec2& /*point*/,
                      const b2Vec2& /*normal*/,
                      float fraction) override {
    if ((fixture->GetFilterData().categoryBits & kTerrainCategory) == 0) return -1.0f;
    fraction_ = fraction;
    return fraction;  // clip the ray here: later reports can only be closer
  }
  float fraction_ = 1.0f;
};

Space BipedalWalkerObservationSpace() {
  constexpr double pi = std::numbers::pi;
  Eigen::VectorXd low(24), high(24);
  low << -pi, -5, -5, -5, -pi, -5, -pi, -5, -0.0, -pi, -5, -pi, -5, -0.0,
      Eigen::VectorXd::Constant(10, -1.0);
  high << pi, 5, 5, 5, pi, 5, pi, 5, 5, pi, 5, pi, 5, 5, Eigen::VectorXd::Constant(10, 1.0);
  return Space::Box(low, high, DType::kFloat32);
}

}  // namespace

void BipedalWalkerOptions::Read(OptionReader& reader) {
  reader.Read("hardcore", &hardcore);
}

BipedalWalker::BipedalWalker(const BipedalWalkerOptions& options, std::string id)
    : options_(options),
      id_(std::move(id)),
      observation_space_(BipedalWalkerObservationSpace()),
      action_space_(Space::Box(4, -1.0, 1.0, DType::kFloat32)) {}

BipedalWalker::BipedalWalker(const BipedalWalkerOptions& options)
    : BipedalWalker(options, options.hardcore ? "BipedalWalkerHardcore-v3" : "BipedalWalker-v3") {}

BipedalWalker::~BipedalWalker() = default;

void BipedalWalker::ContactListener::BeginContact(b2Contact* contact) {
  const b2Body* a = contact->GetFixtureA()->GetBody();
  const b2Body* b = contact->GetFixtureB()->GetBody();
  if (a == env_.hull_ || b == env_.hull_) env_.game_over_ = true;
  for (int side = 0; side < 2; ++side) {
    const b2Body* lower = env_.legs_[2 * side + 1];
    if (a == lower || b == lower) env_.ground_contact_[side] = true;
  }
}

void BipedalWalker::ContactListener::EndContact(b2Contact* contact) {
  const b2Body* a = contact->GetFixtureA()->GetBody();
  const b2Body* b = contact->GetFixtureB()->GetBody();
  for (int side = 0; side < 2; ++side) {  // a plain flag: the last event wins
    const b2Body* lower = env_.legs_[2 * side + 1];
    if (a == lower || b == lower) env_.ground_contact_[side] = false;
  }
}

void BipedalWalker::AddTerrainPolygon(const std::array<b2Vec2, 4>& vertices) {
  b2PolygonShape shape;
  shape.Set(vertices.data(), 4);
  b2FixtureDef fd;
  fd.shape = &shape;
  fd.friction = static_cast<float>(kFriction);
  fd.filter.categoryBits = kTerrainCategory;
  b2BodyDef bd;  // static, at the origin
  world_->CreateBody(&bd)->CreateFixture(&fd);
}

// §14.4: the GRASS / STUMP / STAIRS / PIT state machine over the 200 terrain points.
void BipedalWalker::GenerateTerrain() {
  enum State { kGrass = 0, kStump = 1, kStairs = 2, kPit = 3 };
  constexpr double step = kTerrainStep;
  int state = kGrass;
  double velocity = 0.0, y = kTerrainHeight, original_y = 0.0;
  int counter = kTerrainStartpad;
  bool oneshot = false;
  int stair_steps = 0, stair_width = 0, stair_height = 0;
  terrain_x_.clear();
  terrain_y_.clear();
  obstacles_.clear();
  for (int i = 0; i < kTerrainLength; ++i) {
    const double x = i * step;
    terrain_x_.push_back(x);
    if (state == kGrass && !oneshot) {
      velocity = 0.8 * velocity + 0.01 * Sign(kTerrainHeight - y);
      if (i > kTerrainStartpad) velocity += rng_.Uniform(-1.0, 1.0) / kScale;
      y += velocity;
    } else if (state == kPit && oneshot) {
      counter = 3 + static_cast<int>(rng_.Below(2));  // {3, 4}
      const std::array<b2Vec2, 4> wall = {Vec(x, y), Vec(x + step, y), Vec(x + step, y - 4 * step),
                                          Vec(x, y - 4 * step)};
      AddTerrainPolygon(wall);
      const double shift = step * counter;  // the far wall
      AddTerrainPolygon({Vec(x + shift, y), Vec(x + step + shift, y),
                         Vec(x + step + shift, y - 4 * step), Vec(x + shift, y - 4 * step)});
      counter += 2;
      original_y = y;
      obstacles_.push_back({Obstacle::Kind::kPit, i, 2});
    } else if (state == kPit && !oneshot) {
      y = original_y;
      if (counter > 1) y -= 4 * step;
    } else if (state == kStump && oneshot) {
      counter = 1 + static_cast<int>(rng_.Below(2));  // {1, 2}
      const double side = counter * step;
      AddTerrainPolygon({Vec(x, y), Vec(x + side, y), Vec(x + side, y + side), Vec(x, y + side)});
      obstacles_.push_back({Obstacle::Kind::kStump, i, 1});
    } else if (state == kStairs && oneshot) {
      stair_height = rng_.Uniform(0.0, 1.0) > 0.5 ? 1 : -1;
      stair_width = 4;                                    // randint over [4, 5)
      stair_steps = 3 + static_cast<int>(rng_.Below(2));  // {3, 4}
      original_y = y;
      for (int s = 0; s < stair_steps; ++s) {
        const double x0 = x + (s * stair_width) * step, x1 = x + ((1 + s) * stair_width) * step;
        const double y_top = y + (s * stair_height) * step;
        const double y_bottom = y + (-1 + s * stair_height) * step;
        AddTerrainPolygon({Vec(x0, y_top), Vec(x1, y_top), Vec(x1, y_bottom), Vec(x0, y_bottom)});
      }
      counter = stair_steps * stair_width;
      obstacles_.push_back({Obstacle::Kind::kStairs, i, stair_steps});
    } else if (state == kStairs && !oneshot) {
      const double s = stair_steps * stair_width - counter - stair_height;
      const double n = s / stair_width;  // true division
      y = original_y + (n * stair_height) * step;
    }
    oneshot = false;
    terrain_y_.push_back(y);
    --counter;
    if (counter == 0) {
      counter = kTerrainGrass / 2 + static_cast<int>(rng_.Below(kTerrainGrass / 2));  // {5..9}
      if (state == kGrass && options_.hardcore)
        state = 1 + static_cast<int>(rng_.Below(3));  // STUMP, STAIRS or PIT
      else
        state = kGrass;
      oneshot = true;
    }
  }
  for (int i = 0; i + 1 < kTerrainLength; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(Vec(terrain_x_[i], terrain_y_[i]), Vec(terrain_x_[i + 1], terrain_y_[i + 1]));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.friction = static_cast<float>(kFriction);
    fd.filter.categoryBits = kTerrainCategory;
    b2BodyDef bd;
    world_->CreateBody(&bd)->CreateFixture(&fd);
  }
}

// §14.2: hull, then per leg i = −1, +1 the upper leg, hip, lower leg, knee.
void BipedalWalker::CreateWalker() {
  const double init_x = kTerrainStep * kTerrainStartpad / 2;
  const double init_y = kTerrainHeight + 2 * kLegH;

  const double hull_px[5][2] = {{-30, 9}, {6, 9}, {34, 1}, {34, -8}, {-30, -8}};
  b2Vec2 hull_vertices[5];
  for (int v = 0; v < 5; ++v)
    hull_vertices[v] = Vec(hull_px[v][0] / kScale, hull_px[v][1] / kScale);
  b2PolygonShape hull_shape;
  hull_shape.Set(hull_vertices, 5);
  b2FixtureDef hull_fd;
  hull_fd.shape = &hull_shape;
  hull_fd.density = 5.0f;
  hull_fd.friction = 0.1f;
  hull_fd.restitution = 0.0f;
  hull_fd.filter.categoryBits = kWalkerCategory;
  hull_fd.filter.maskBits = kTerrainCategory;
  b2BodyDef hull_bd;
  hull_bd.type = b2_dynamicBody;
  hull_bd.position = Vec(init_x, init_y);
  hull_ = world_->CreateBody(&hull_bd);
  hull_->CreateFixture(&hull_fd);
  hull_->ApplyForceToCenter(Vec(rng_.Uniform(-kInitialRandom, kInitialRandom), 0.0), true);

  b2PolygonShape upper_shape, lower_shape;
  upper_shape.SetAsBox(static_cast<float>(kLegW / 2), static_cast<float>(kLegH / 2));
  lower_shape.SetAsBox(static_cast<float>(0.8 * kLegW / 2), static_cast<float>(kLegH / 2));
  const auto leg_fixture = [](const b2PolygonShape* shape) {
    b2FixtureDef fd;  // friction: Box2D's default 0.2
    fd.shape = shape;
    fd.density = 1.0f;
    fd.restitution = 0.0f;
    fd.filter.categoryBits = kWalkerCategory;
    fd.filter.maskBits = kTerrainCategory;
    return fd;
  };
  const b2FixtureDef upper_fd = leg_fixture(&upper_shape), lower_fd = leg_fixture(&lower_shape);

  for (int side = 0; side < 2; ++side) {
    const int i = side == 0 ? -1 : 1;
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.angle = static_cast<float>(i * kLegInitialAngle);
    bd.position = Vec(init_x, init_y - kLegH / 2 - kLegDown);
    b2Body* upper = world_->CreateBody(&bd);
    upper->CreateFixture(&upper_fd);

    // Anchors as listed, not Initialize(). referenceAngle = angle_B − angle_A at creation, what
    // pybox2d's joint definition sets when none is passed (§14.2): i·0.05 at the hips (the hull
    // is at 0), 0 at the knees (both leg parts at i·0.05). Joint angles and limits count from it.
    b2RevoluteJointDef hip;
    hip.bodyA = hull_;
    hip.bodyB = upper;
    hip.localAnchorA = Vec(0, kLegDown);
    hip.localAnchorB = Vec(0, kLegH / 2);
    hip.referenceAngle = upper->GetAngle() - hull_->GetAngle();
    hip.enableMotor = true;
    hip.enableLimit = true;
    hip.maxMotorTorque = static_cast<float>(kMotorsTorque);
    hip.motorSpeed = static_cast<float>(i);
    hip.lowerAngle = -0.8f;
    hip.upperAngle = 1.1f;
    legs_[2 * side] = upper;
    joints_[2 * side] = static_cast<b2RevoluteJoint*>(world_->CreateJoint(&hip));

    bd.position = Vec(init_x, init_y - kLegH * 3 / 2 - kLegDown);
    b2Body* lower = world_->CreateBody(&bd);
    lower->CreateFixture(&lower_fd);

    b2RevoluteJointDef knee;
    knee.bodyA = upper;
    knee.bodyB = lower;
    knee.localAnchorA = Vec(0, -kLegH / 2);
    knee.localAnchorB = Vec(0, kLegH / 2);
    knee.referenceAngle = lower->GetAngle() - upper->GetAngle();
    knee.enableMotor = true;
    knee.enableLimit = true;
    knee.maxMotorTorque = static_cast<float>(kMotorsTorque);
    knee.motorSpeed = 1.0f;
    knee.lowerAngle = -1.6f;
    knee.upperAngle = -0.1f;
    legs_[2 * side + 1] = lower;
    joints_[2 * side + 1] = static_cast<b2RevoluteJoint*>(world_->CreateJoint(&knee));
  }
}

Eigen::VectorXd BipedalWalker::Reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.Seed(*seed);
  // A fresh world (the old one, its bodies and contacts go without listener callbacks).
  world_.reset();
  hull_ = nullptr;
  legs_ = {};
  joints_ = {};
  world_ = std::make_unique<b2World>(b2Vec2(0.0f, -10.0f));  // allowSleeping: default true
  world_->SetContactListener(&listener_);
  game_over_ = false;
  ground_contact_ = {false, false};
  GenerateTerrain();
  CreateWalker();
  // Gymnasium returns step([0, 0, 0, 0])'s observation; that step's reward (prev_shaping None)
  // is discarded, its shaping becomes the baseline.
  const Eigen::VectorXd obs = Simulate(Eigen::VectorXd::Zero(4));
  prev_forward_ = 130.0 * hull_->GetPosition().x / kScale;
  prev_angle_ = 5.0 * std::abs(static_cast<double>(hull_->GetAngle()));
  return obs;
}

Eigen::VectorXd BipedalWalker::Simulate(const Eigen::VectorXd& action) {
  // 2.3's motor setters woke the bodies; 2.3's SetAwake(true) acted only on sleeping bodies.
  for (b2Body* body : {hull_, legs_[0], legs_[1], legs_[2], legs_[3]})
    if (!body->IsAwake()) body->SetAwake(true);
  for (int j = 0; j < 4; ++j) {
    const double speed = (j % 2 == 0) ? kSpeedHip : kSpeedKnee;
    joints_[j]->SetMotorSpeed(static_cast<float>(speed * Sign(action(j))));
    joints_[j]->SetMaxMotorTorque(static_cast<float>(kMotorsTorque * Clip01(std::abs(action(j)))));
  }
  world_->Step(static_cast<float>(1.0 / kFps), 6 * 30, 2 * 30);

  const b2Vec2 pos = hull_->GetPosition();
  const b2Vec2 vel = hull_->GetLinearVelocity();
  for (int k = 0; k < 10; ++k) {
    LidarCallback lidar;
    const double angle = 1.5 * k / 10.0;
    const b2Vec2 p2 =
        Vec(pos.x + std::sin(angle) * kLidarRange, pos.y - std::cos(angle) * kLidarRange);
    world_->RayCast(&lidar, pos, p2);
    lidar_[k] = lidar.fraction_;
  }

  Eigen::VectorXd obs(24);
  obs(0) = hull_->GetAngle();
  obs(1) = 2.0 * hull_->GetAngularVelocity() / kFps;
  obs(2) = 0.3 * vel.x * (kViewportW / kScale) / kFps;
  obs(3) = 0.3 * vel.y * (kViewportH / kScale) / kFps;
  for (int side = 0; side < 2; ++side) {
    const b2RevoluteJoint* hip = joints_[2 * side];
    const b2RevoluteJoint* knee = joints_[2 * side + 1];
    const int o = 4 + 5 * side;
    obs(o) = hip->GetJointAngle();
    obs(o + 1) = hip->GetJointSpeed() / kSpeedHip;
    obs(o + 2) = knee->GetJointAngle() + 1.0;
    obs(o + 3) = knee->GetJointSpeed() / kSpeedKnee;
    obs(o + 4) = ground_contact_[side] ? 1.0 : 0.0;
  }
  for (int k = 0; k < 10; ++k) obs(14 + k) = lidar_[k];
  return RoundToFloat32(obs);  // np.array(state, dtype=np.float32)
}

StepResult BipedalWalker::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id_);  // before anything is written
  if (!world_) ThrowInvalid(id_ + " Step", "called before the first Reset");

  StepResult result;
  result.observation = Simulate(action);
  const double x = hull_->GetPosition().x;
  const double angle = hull_->GetAngle();

  // shaping = 130·x/SCALE − 5·|angle|; reward = shaping − prev_shaping − torque cost (§14.5).
  const double forward = 130.0 * x / kScale, angle_penalty = 5.0 * std::abs(angle);
  const double shaping = forward - angle_penalty;
  const double prev_shaping = prev_forward_ - prev_angle_;
  double reward = shaping - prev_shaping;
  double torque_cost = 0.0;
  for (int j = 0; j < 4; ++j) {
    const double cost = 0.00035 * kMotorsTorque * Clip01(std::abs(action(j)));
    reward -= cost;
    torque_cost += cost;
  }
  double reward_forward = forward - prev_forward_;
  double reward_angle = -(angle_penalty - prev_angle_);
  double reward_torque = -torque_cost, reward_fall = 0.0;
  prev_forward_ = forward;
  prev_angle_ = angle_penalty;

  const bool hull_contact = game_over_;
  if (game_over_ || x < 0) {  // the fall replaces the step's reward
    reward = -100.0;
    reward_forward = reward_angle = reward_torque = 0.0;
    reward_fall = -100.0;
    result.terminated = true;
  }
  if (x > kTerrainEnd) result.terminated = true;

  result.reward = reward;
  result.info = {{"reward_forward", reward_forward},
                 {"reward_angle", reward_angle},
                 {"reward_torque", reward_torque},
                 {"reward_fall", reward_fall},
                 {"x_position", x},
                 {"x_velocity", hull_->GetLinearVelocity().x},
                 {"hull_contact", hull_contact ? 1.0 : 0.0}};
  return result;
}

namespace {

std::unique_ptr<Env> MakeBipedalWalker(OptionReader& reader, bool hardcore, const char* id) {
  BipedalWalkerOptions options;
  options.hardcore = hardcore;
  options.Read(reader);
  return std::make_unique<BipedalWalker>(options, id);
}

}  // namespace

void RegisterBipedalWalker() {
  RegisterEnv({"BipedalWalker-v3", 1600, 300.0, "box2d",
               [](OptionReader& r) { return MakeBipedalWalker(r, false, "BipedalWalker-v3"); }});
  RegisterEnv({"BipedalWalkerHardcore-v3", 2000, 300.0, "box2d", [](OptionReader& r) {
                 return MakeBipedalWalker(r, true, "BipedalWalkerHardcore-v3");
               }});
}

}  // namespace mnemo::envs
