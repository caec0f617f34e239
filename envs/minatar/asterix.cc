#include "envs/minatar/asterix.h"

#include <algorithm>
#include <array>

#include "envs/builtin_envs.h"
#include "envs/minatar/minatar_env.h"

namespace mnemo::envs::minatar {

const std::vector<std::string>& Asterix::channel_names() const {
  static const std::vector<std::string> names = {"player", "enemy", "trail", "gold"};
  return names;
}

const std::vector<int>& Asterix::minimal_action_set() const {
  static const std::vector<int> actions = {kNoop, kLeft, kUp, kRight, kDown};
  return actions;
}

void Asterix::Reset(NumpyRandomState& /*rng*/) {
  state_ = {};
}

void Asterix::Spawn(NumpyRandomState& rng) {
  const bool moves_right = rng.RandomSample() < 0.5;
  const bool is_gold = rng.RandomSample() < 1.0 / 3.0;
  // The empty slots in increasing order, as the reference's list (a fixed array: no allocation).
  std::array<std::size_t, 8> empty{};
  std::size_t num_empty = 0;
  for (std::size_t i = 0; i < state_.entities.size(); ++i)
    if (!state_.entities[i]) empty[num_empty++] = i;
  if (num_empty == 0) return;
  const std::size_t slot =
      empty[static_cast<std::size_t>(rng.RandInt(0, static_cast<std::int64_t>(num_empty)))];
  state_.entities[slot] =
      Entity{moves_right ? 0 : 9, static_cast<int>(slot) + 1, moves_right, is_gold};
}

int Asterix::Contact(std::size_t slot) {
  std::optional<Entity>& e = state_.entities[slot];
  if (!e || e->x != state_.player_x || e->y != state_.player_y) return 0;
  if (e->is_gold) {
    e.reset();
    return 1;
  }
  state_.terminal = true;
  return 0;
}

int Asterix::Act(int action, NumpyRandomState& rng) {
  State& s = state_;
  if (s.terminal) return 0;
  int reward = 0;
  if (s.spawn_timer == 0) {
    Spawn(rng);
    s.spawn_timer = s.spawn_speed;
  }
  if (action == kLeft) s.player_x = std::max(0, s.player_x - 1);
  if (action == kRight) s.player_x = std::min(9, s.player_x + 1);
  if (action == kUp) s.player_y = std::max(1, s.player_y - 1);
  if (action == kDown) s.player_y = std::min(8, s.player_y + 1);

  for (std::size_t i = 0; i < s.entities.size(); ++i) reward += Contact(i);
  if (s.move_timer == 0) {
    s.move_timer = s.move_speed;
    for (std::size_t i = 0; i < s.entities.size(); ++i) {
      std::optional<Entity>& e = s.entities[i];
      if (!e) continue;
      e->x += e->moves_right ? 1 : -1;
      if (e->x < 0 || e->x > 9) {
        e.reset();
      } else {
        reward += Contact(i);
      }
    }
  }
  s.spawn_timer -= 1;
  s.move_timer -= 1;
  if (ramping_ && (s.spawn_speed > 1 || s.move_speed > 1)) {
    if (s.ramp_timer >= 0) {
      s.ramp_timer -= 1;
    } else {
      if (s.move_speed > 1 && s.ramp_index % 2 == 1) s.move_speed -= 1;
      if (s.spawn_speed > 1) s.spawn_speed -= 1;
      s.ramp_index += 1;
      s.ramp_timer = kRampInterval;
    }
  }
  return reward;
}

template <class SetCell>
void Asterix::Draw(SetCell set) const {
  set(state_.player_y, state_.player_x, 0);
  for (const std::optional<Entity>& e : state_.entities) {
    if (!e) continue;
    set(e->y, e->x, e->is_gold ? 3 : 1);
    const int back_x = e->moves_right ? e->x - 1 : e->x + 1;
    if (back_x >= 0 && back_x <= 9) set(e->y, back_x, 2);
  }
}

Grid Asterix::Observe() const {
  Grid grid(4);
  Draw(GridWriter{&grid});
  return grid;
}

void Asterix::ObserveInto(double* out) const {
  Draw(CellWriter{out, 4});
}

}  // namespace mnemo::envs::minatar

namespace mnemo::envs {

void RegisterMinAtarAsterix() {
  RegisterMinAtarGame("Asterix", [](bool ramping) -> std::unique_ptr<minatar::Game> {
    return std::make_unique<minatar::Asterix>(ramping);
  });
}

}  // namespace mnemo::envs
