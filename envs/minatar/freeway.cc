#include "envs/minatar/freeway.h"

#include <algorithm>
#include <cstdlib>

#include "envs/builtin_envs.h"
#include "envs/minatar/minatar_env.h"

namespace mnemo::envs::minatar {
namespace {

int FreewayWrap(int x) {
  return x < 0 ? 9 : (x > 9 ? 0 : x);
}

}  // namespace

const std::vector<std::string>& Freeway::channel_names() const {
  static const std::vector<std::string> names = {"chicken", "car",    "speed1", "speed2",
                                                 "speed3",  "speed4", "speed5"};
  return names;
}

const std::vector<int>& Freeway::minimal_action_set() const {
  static const std::vector<int> actions = {kNoop, kUp, kDown};
  return actions;
}

void Freeway::RandomizeCars(NumpyRandomState& rng, bool initial) {
  int magnitude[8];
  for (int& m : magnitude) m = static_cast<int>(rng.RandInt(1, 6));
  for (int i = 0; i < 8; ++i) {
    const double u = rng.RandomSample();
    const int direction = u < 0.5 ? -1 : (u > 0.5 ? 1 : 0);
    const int speed = magnitude[i] * direction;
    Car& car = state_.cars[static_cast<std::size_t>(i)];
    if (initial) {
      car.x = 0;
      car.y = i + 1;
    }
    car.timer = std::abs(speed);
    car.speed = speed;
  }
}

void Freeway::Reset(NumpyRandomState& rng) {
  state_ = {};
  RandomizeCars(rng, /*initial=*/true);
  state_.pos = 9;
  state_.move_timer = kPlayerSpeed;
  state_.terminate_timer = kTimeLimit;
  state_.terminal = false;
}

int Freeway::Act(int action, NumpyRandomState& rng) {
  State& s = state_;
  if (s.terminal) return 0;
  int reward = 0;
  if (action == kUp && s.move_timer == 0) {
    s.move_timer = kPlayerSpeed;
    s.pos = std::max(0, s.pos - 1);
  } else if (action == kDown && s.move_timer == 0) {
    s.move_timer = kPlayerSpeed;
    s.pos = std::min(9, s.pos + 1);
  }
  if (s.pos == 0) {
    reward += 1;
    RandomizeCars(rng, /*initial=*/false);
    s.pos = 9;
  }
  for (Car& car : s.cars) {
    if (car.x == 4 && car.y == s.pos) s.pos = 9;
    if (car.timer == 0) {
      car.timer = std::abs(car.speed);
      car.x = FreewayWrap(car.x + (car.speed > 0 ? 1 : -1));
      if (car.x == 4 && car.y == s.pos) s.pos = 9;
    } else {
      car.timer -= 1;
    }
  }
  if (s.move_timer > 0) s.move_timer -= 1;
  s.terminate_timer -= 1;
  if (s.terminate_timer < 0) s.terminal = true;
  return reward;
}

template <class SetCell>
void Freeway::Draw(SetCell set) const {
  set(state_.pos, 4, 0);
  for (const Car& car : state_.cars) {
    set(car.y, car.x, 1);
    const int trail_x = FreewayWrap(car.speed > 0 ? car.x - 1 : car.x + 1);
    // Speed 0 (a direction uniform of exactly 0.5, probability 2^-53) has no trail channel in the
    // reference (§9.11); it is drawn in speed1 here.
    set(car.y, trail_x, 1 + std::max(1, std::abs(car.speed)));
  }
}

Grid Freeway::Observe() const {
  Grid grid(7);
  Draw(GridWriter{&grid});
  return grid;
}

void Freeway::ObserveInto(double* out) const {
  Draw(CellWriter{out, 7});
}

}  // namespace mnemo::envs::minatar

namespace mnemo::envs {

void RegisterMinAtarFreeway() {
  RegisterMinAtarGame("Freeway", [](bool ramping) -> std::unique_ptr<minatar::Game> {
    return std::make_unique<minatar::Freeway>(ramping);
  });
}

}  // namespace mnemo::envs
