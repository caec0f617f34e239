#include "envs/box2d/lunar_lander.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>

#include "core/errors.h"
#include "core/float32.h"
#include "envs/box2d/box2d_math.h"
#include "envs/builtin_envs.h"
#include "envs/registry.h"

namespace mnemo::envs {
namespace {

using C = LunarLanderConstants;

// LANDER_POLY in pixels (§15.1), convex, counter-clockwise from the top left.
constexpr double kLanderPoly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10},
                                      {17, -10}, {17, 0},  {14, 17}};

constexpr std::uint16_t kMoonCategory = 0x0001;
constexpr std::uint16_t kLanderCategory = 0x0010;
constexpr std::uint16_t kLegCategory = 0x0020;

Space LunarLanderObservationSpace() {
  const double pi = std::numbers::pi;
  Eigen::VectorXd high(8);
  high << 1.5, 1.5, 5.0, 5.0, pi, 5.0, 1.0, 1.0;  // v2 declared bounds (§15.3.7)
  Eigen::VectorXd low = -high;
  low(6) = low(7) = 0.0;
  return Space::Box(low, high, DType::kFloat32);
}

using box2d_math::Vec;

double WindProfile(int idx) {  // tanh(sin(0.02 k) + sin(0.01 π k)) ∈ (−1, 1)
  return std::tanh(std::sin(0.02 * idx) + std::sin(std::numbers::pi * 0.01 * idx));
}

}  // namespace

// BeginContact with the lander body ⇒ game over; Begin/EndContact with a leg ⇒ its ground flag
// (a plain boolean, the last event wins, as in Gymnasium's listener).
class LunarLander::ContactListener : public b2ContactListener {
 public:
  explicit ContactListener(LunarLander* env) : env_(env) {}
  void BeginContact(b2Contact* contact) override { Update(contact, true); }
  void EndContact(b2Contact* contact) override { Update(contact, false); }

 private:
  void Update(b2Contact* contact, bool begin) {
    const b2Body* a = contact->GetFixtureA()->GetBody();
    const b2Body* b = contact->GetFixtureB()->GetBody();
    if (begin && (a == env_->lander_ || b == env_->lander_)) env_->game_over_ = true;
    for (int i = 0; i < 2; ++i)
      if (a == env_->legs_[i] || b == env_->legs_[i]) env_->leg_contact_[i] = begin;
  }
  LunarLander* env_;
};

void LunarLanderOptions::Read(OptionReader& reader) {
  reader.Read("continuous", &continuous);
  reader.Read("gravity", &gravity);
  reader.Read("enable_wind", &enable_wind);
  reader.Read("wind_power", &wind_power);
  reader.Read("turbulence_power", &turbulence_power);
}

void LunarLanderOptions::Validate(const std::string& id) const {
  if (!(gravity > -12.0 && gravity < 0.0))
    ThrowInvalid(id + " option gravity", "must be in (-12, 0) (got " + FormatNumber(gravity) + ")");
  if (!(wind_power >= 0.0 && wind_power <= 20.0))
    ThrowInvalid(id + " option wind_power",
                 "must be in [0, 20] (got " + FormatNumber(wind_power) + ")");
  if (!(turbulence_power >= 0.0 && turbulence_power <= 2.0))
    ThrowInvalid(id + " option turbulence_power",
                 "must be in [0, 2] (got " + FormatNumber(turbulence_power) + ")");
}

LunarLander::LunarLander(const LunarLanderOptions& options, std::string id)
    : options_(options),
      id_(std::move(id)),
      observation_space_(LunarLanderObservationSpace()),
      action_space_(options.continuous ? Space::Box(2, -1.0, 1.0, DType::kFloat32)
                                       : Space::Discrete(4)),
      listener_(std::make_unique<ContactListener>(this)) {
  options_.Validate(id_);
  // Build the state Reset(0) gives (so that a Step before any Reset is well defined); a first
  // unseeded Reset() still starts from seed 0 (env.h).
  Reset(0);
  first_reset_pending_ = true;
}

LunarLander::~LunarLander() {
  world_.reset();  // before the listener it points to
}

void LunarLander::BuildWorld() {
  world_.reset();  // destroys every body, joint and contact of the previous episode
  world_ = std::make_unique<b2World>(Vec(0.0, options_.gravity));
  world_->SetAllowSleeping(true);  // the landing signal (§17.2.3)
  world_->SetContactListener(listener_.get());
  game_over_ = false;
  leg_contact_ = {false, false};
  prev_shaping_.reset();

  // Terrain (§15.2.2): 12 heights, the 5 around the pad flattened, smoothed with factor 0.33.
  std::array<double, C::kChunks + 1> height;
  for (double& h : height) h = rng_.Uniform(0.0, C::kH / 2.0);
  std::array<double, C::kChunks> chunk_x;
  for (int i = 0; i < C::kChunks; ++i) chunk_x[i] = C::kW / (C::kChunks - 1) * i;
  for (int i = C::kChunks / 2 - 2; i <= C::kChunks / 2 + 2; ++i) height[i] = C::kHelipadY;
  for (int i = 0; i < C::kChunks; ++i) {
    const double left = height[(i + C::kChunks) % (C::kChunks + 1)];  // h[−1] = h[11]
    smooth_y_[i] = 0.33 * (left + height[i] + height[i + 1]);
  }

  b2BodyDef moon_def;  // static by default
  moon_ = world_->CreateBody(&moon_def);
  b2EdgeShape edge;
  edge.SetTwoSided(Vec(0.0, 0.0), Vec(C::kW, 0.0));
  b2FixtureDef base;  // Box2D defaults: friction 0.2, density 0, category 1
  base.shape = &edge;
  moon_->CreateFixture(&base);
  for (int i = 0; i < C::kChunks - 1; ++i) {
    edge.SetTwoSided(Vec(chunk_x[i], smooth_y_[i]), Vec(chunk_x[i + 1], smooth_y_[i + 1]));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.density = 0.0f;
    fd.friction = 0.1f;
    fd.filter.categoryBits = kMoonCategory;
    moon_->CreateFixture(&fd);
  }

  // Lander (§15.2.4).
  const double x0 = C::kW / 2.0, y0 = C::kH;
  b2BodyDef lander_def;
  lander_def.type = b2_dynamicBody;
  lander_def.position = Vec(x0, y0);
  lander_def.angle = 0.0f;
  lander_ = world_->CreateBody(&lander_def);
  b2Vec2 poly[6];
  for (int k = 0; k < 6; ++k)
    poly[k] = Vec(kLanderPoly[k][0] / C::kScale, kLanderPoly[k][1] / C::kScale);
  b2PolygonShape lander_shape;
  lander_shape.Set(poly, 6);
  b2FixtureDef lander_fixture;
  lander_fixture.shape = &lander_shape;
  lander_fixture.density = 5.0f;
  lander_fixture.friction = 0.1f;
  lander_fixture.restitution = 0.0f;
  lander_fixture.filter.categoryBits = kLanderCategory;
  lander_fixture.filter.maskBits = kMoonCategory;
  lander_->CreateFixture(&lander_fixture);
  const double fx = rng_.Uniform(-C::kInitialRandom, C::kInitialRandom);
  const double fy = rng_.Uniform(-C::kInitialRandom, C::kInitialRandom);
  lander_->ApplyForceToCenter(Vec(fx, fy), true);

  // Wind phases (§15.2.5, v3 semantics: drawn at reset from the env's generator).
  if (options_.enable_wind) {
    wind_idx_ = static_cast<int>(rng_.Below(19998)) - 9999;  // [−9999, 9999)
    torque_idx_ = static_cast<int>(rng_.Below(19998)) - 9999;
  }

  // Legs (§15.2.6): i = −1 → legs[0] on the +x side, i = +1 → legs[1].
  for (int k = 0; k < 2; ++k) {
    const double i = k == 0 ? -1.0 : 1.0;
    b2BodyDef leg_def;
    leg_def.type = b2_dynamicBody;
    leg_def.position = Vec(x0 - i * C::kLegAway, y0);
    leg_def.angle = static_cast<float>(i * 0.05);
    legs_[k] = world_->CreateBody(&leg_def);
    b2PolygonShape leg_shape;
    leg_shape.SetAsBox(static_cast<float>(C::kLegW), static_cast<float>(C::kLegH));
    b2FixtureDef leg_fixture;
    leg_fixture.shape = &leg_shape;
    leg_fixture.density = 1.0f;
    leg_fixture.restitution = 0.0f;  // friction: Box2D default 0.2
    leg_fixture.filter.categoryBits = kLegCategory;
    leg_fixture.filter.maskBits = kMoonCategory;
    legs_[k]->CreateFixture(&leg_fixture);

    b2RevoluteJointDef joint;
    joint.bodyA = lander_;
    joint.bodyB = legs_[k];
    joint.localAnchorA = Vec(0.0, 0.0);
    joint.localAnchorB = Vec(i * C::kLegAway, C::kLegDown);  // not coincident at creation
    // angle_B − angle_A at creation (i·0.05), as pybox2d's joint definition sets it when none is
    // passed (§15.2.6): the limits below count from it.
    joint.referenceAngle = legs_[k]->GetAngle() - lander_->GetAngle();
    joint.enableMotor = true;
    joint.enableLimit = true;
    joint.maxMotorTorque = static_cast<float>(C::kLegSpringTorque);
    joint.motorSpeed = static_cast<float>(0.3 * i);
    joint.lowerAngle = static_cast<float>(k == 0 ? 0.9 - 0.5 : -0.9);
    joint.upperAngle = static_cast<float>(k == 0 ? 0.9 : -0.9 + 0.5);
    world_->CreateJoint(&joint);
  }
}

Eigen::VectorXd LunarLander::Reset(std::optional<std::uint64_t> seed) {
  if (seed)
    rng_.Seed(*seed);
  else if (first_reset_pending_)
    rng_.Seed(0);
  first_reset_pending_ = false;
  BuildWorld();
  const Eigen::VectorXd noop = options_.continuous ? Eigen::VectorXd(Eigen::VectorXd::Zero(2))
                                                   : Eigen::VectorXd(Eigen::VectorXd::Zero(1));
  return Simulate(noop).observation;  // its reward only sets prev_shaping
}

StepResult LunarLander::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id_);  // size, finiteness, Discrete range: before anything
  return Simulate(action);
}

std::array<double, 8> LunarLander::State() const {
  const b2Vec2 pos = lander_->GetPosition(), vel = lander_->GetLinearVelocity();
  return {(pos.x - C::kW / 2.0) / (C::kW / 2.0),
          (pos.y - (C::kHelipadY + C::kLegDown)) / (C::kH / 2.0),
          vel.x * (C::kW / 2.0) / C::kFps,
          vel.y * (C::kH / 2.0) / C::kFps,
          lander_->GetAngle(),
          20.0 * lander_->GetAngularVelocity() / C::kFps,
          leg_contact_[0] ? 1.0 : 0.0,
          leg_contact_[1] ? 1.0 : 0.0};
}

StepResult LunarLander::Simulate(const Eigen::VectorXd& action) {
  // 1. Wind and turbulence while airborne (§15.3.1).
  double wind_force = 0.0, wind_torque = 0.0;
  if (options_.enable_wind && !(leg_contact_[0] || leg_contact_[1])) {
    wind_force = WindProfile(wind_idx_++) * options_.wind_power;
    lander_->ApplyForceToCenter(Vec(wind_force, 0.0), true);
    wind_torque = WindProfile(torque_idx_++) * options_.turbulence_power;
    lander_->ApplyTorque(static_cast<float>(wind_torque), true);
  }

  // 2. Engines (§15.3.2–4). Continuous actions: clipped to [−1, 1] and cast to float32.
  float a0 = 0.0f, a1 = 0.0f;
  int discrete = 0;
  if (options_.continuous) {
    a0 = static_cast<float>(std::clamp(action(0), -1.0, 1.0));
    a1 = static_cast<float>(std::clamp(action(1), -1.0, 1.0));
  } else {
    discrete = static_cast<int>(action(0));
  }
  const double angle = lander_->GetAngle();
  const double tip_x = std::sin(angle), tip_y = std::cos(angle);  // body up-axis
  const double side_x = -tip_y, side_y = tip_x;
  const double d0 = rng_.Uniform(-1.0, 1.0) / C::kScale;  // dispersion, drawn every step
  const double d1 = rng_.Uniform(-1.0, 1.0) / C::kScale;
  const b2Vec2 pos = lander_->GetPosition();

  double m_power = 0.0;
  if (options_.continuous ? a0 > 0.0f : discrete == 2) {
    m_power = options_.continuous ? (std::clamp(static_cast<double>(a0), 0.0, 1.0) + 1.0) * 0.5
                                  : 1.0;  // ∈ [0.5, 1]
    const double ox = tip_x * (C::kMainEngineY + 2.0 * d0) + side_x * d1;
    const double oy = -tip_y * (C::kMainEngineY + 2.0 * d0) - side_y * d1;
    lander_->ApplyLinearImpulse(
        Vec(-ox * C::kMainEnginePower * m_power, -oy * C::kMainEnginePower * m_power),
        Vec(pos.x + ox, pos.y + oy), true);
  }

  double s_power = 0.0;
  if (options_.continuous ? std::abs(a1) > 0.5f : (discrete == 1 || discrete == 3)) {
    double direction;
    if (options_.continuous) {
      direction = a1 > 0.0f ? 1.0 : -1.0;  // sign(a1), |a1| > 0.5 here
      s_power = std::clamp(static_cast<double>(std::abs(a1)), 0.5, 1.0);
    } else {
      direction = discrete - 2;  // 1 → −1, 3 → +1
      s_power = 1.0;
    }
    const double lever = 3.0 * d1 + direction * C::kSideEngineAway;
    const double ox = tip_x * d0 + side_x * lever;
    const double oy = -tip_y * d0 - side_y * lever;
    // The reference's point uses 17 px sideways but SIDE_ENGINE_HEIGHT (14 px) upwards.
    const b2Vec2 point =
        Vec(pos.x + ox - tip_x * 17.0 / C::kScale, pos.y + oy + tip_y * C::kSideEngineHeight);
    lander_->ApplyLinearImpulse(
        Vec(-ox * C::kSideEnginePower * s_power, -oy * C::kSideEnginePower * s_power), point, true);
  }

  // 3. Physics.
  world_->Step(static_cast<float>(1.0 / C::kFps), 6 * 30, 2 * 30);

  // 4. Observation and reward (§15.3.7–9).
  const std::array<double, 8> s = State();
  const double shaping = -100.0 * std::sqrt(s[0] * s[0] + s[1] * s[1]) -
                         100.0 * std::sqrt(s[2] * s[2] + s[3] * s[3]) - 100.0 * std::abs(s[4]) +
                         10.0 * s[6] + 10.0 * s[7];
  double reward_shaping = prev_shaping_ ? shaping - *prev_shaping_ : 0.0;
  prev_shaping_ = shaping;
  double reward_main = -0.30 * m_power, reward_side = -0.03 * s_power, reward_terminal = 0.0;

  bool terminated = false;
  if (game_over_ || std::abs(s[0]) >= 1.0) {
    terminated = true;
    reward_terminal = -100.0;
  }
  const bool awake = lander_->IsAwake();
  if (!awake) {  // at rest: checked second, wins over a crash
    terminated = true;
    reward_terminal = 100.0;
  }
  if (terminated) reward_shaping = reward_main = reward_side = 0.0;  // replaced by ±100

  StepResult result;
  result.observation.resize(8);
  for (int k = 0; k < 8; ++k) result.observation(k) = RoundToFloat32(s[k]);  // float32 state
  result.reward = terminated ? reward_terminal : reward_shaping + reward_main + reward_side;
  result.terminated = terminated;
  result.info = {{"reward_shaping", reward_shaping},
                 {"reward_main_fuel", reward_main},
                 {"reward_side_fuel", reward_side},
                 {"reward_terminal", reward_terminal},
                 {"shaping", shaping},
                 {"main_power", m_power},
                 {"side_power", s_power},
                 {"game_over", game_over_ ? 1.0 : 0.0},
                 {"awake", awake ? 1.0 : 0.0},
                 {"wind_force", wind_force},
                 {"wind_torque", wind_torque}};
  return result;
}

void LunarLander::PlaceLander(
    double x, double y, double angle, double vx, double vy, double omega) {
  const b2Transform old_frame = lander_->GetTransform();
  const b2Transform new_frame(Vec(x, y), b2Rot(static_cast<float>(angle)));
  const float old_angle = lander_->GetAngle();
  const b2Vec2 origin = new_frame.p;
  for (b2Body* body : {lander_, legs_[0], legs_[1]}) {
    // Pose relative to the lander's old frame, re-expressed in the new one.
    const b2Vec2 local = b2MulT(old_frame, body->GetPosition());
    const float relative_angle = body->GetAngle() - old_angle;
    body->SetTransform(b2Mul(new_frame, local), static_cast<float>(angle) + relative_angle);
  }
  for (b2Body* body : {lander_, legs_[0], legs_[1]}) {
    const b2Vec2 r = body->GetWorldCenter() - origin;  // v = v0 + ω × r at the centre of mass
    body->SetLinearVelocity(Vec(vx - omega * r.y, vy + omega * r.x));
    body->SetAngularVelocity(static_cast<float>(omega));
    body->SetAwake(true);
  }
}

namespace {

std::unique_ptr<Env> MakeLunarLander(OptionReader& reader, const std::string& id, bool continuous) {
  LunarLanderOptions options;
  options.continuous = continuous;
  options.Read(reader);
  return std::make_unique<LunarLander>(options, id);
}

}  // namespace

void RegisterLunarLander() {
  RegisterEnv({"LunarLander-v2", 1000, 200.0, "box2d",
               [](OptionReader& r) { return MakeLunarLander(r, "LunarLander-v2", false); }});
  RegisterEnv({"LunarLanderContinuous-v2", 1000, 200.0, "box2d", [](OptionReader& r) {
                 return MakeLunarLander(r, "LunarLanderContinuous-v2", true);
               }});
}

}  // namespace mnemo::envs
