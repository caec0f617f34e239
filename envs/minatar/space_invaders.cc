#include "envs/minatar/space_invaders.h"

#include <algorithm>
#include <cstdlib>

#include "envs/builtin_envs.h"
#include "envs/minatar/minatar_env.h"

namespace mnemo::envs::minatar {
namespace {

using InvadersMap = SpaceInvaders::Map;

void InvadersFillAliens(InvadersMap& aliens) {
  for (int y = 0; y <= 3; ++y)
    for (int x = 2; x <= 7; ++x) aliens[y][x] = true;
}

int InvadersCount(const InvadersMap& map) {
  int n = 0;
  for (const auto& row : map)
    for (bool b : row) n += b ? 1 : 0;
  return n;
}

// Whether any alien is left: stops at the first one, near the start of the map while the
// formation stands (a count of all 100 cells on every step was a quarter of the step's time).
bool InvadersAny(const InvadersMap& map) {
  for (const auto& row : map)
    for (bool b : row)
      if (b) return true;
  return false;
}

bool InvadersColumnOccupied(const InvadersMap& map, int x) {
  for (int y = 0; y < kGridSize; ++y)
    if (map[y][x]) return true;
  return false;
}

// The smaller of the columns pos − d, pos + d that is on the grid and holds an alien, or −1.
int InvadersNearestOccupied(const InvadersMap& map, int pos, int d) {
  if (pos - d >= 0 && InvadersColumnOccupied(map, pos - d)) return pos - d;
  if (d > 0 && pos + d < kGridSize && InvadersColumnOccupied(map, pos + d)) return pos + d;
  return -1;
}

}  // namespace

const std::vector<std::string>& SpaceInvaders::channel_names() const {
  static const std::vector<std::string> names = {"cannon",      "alien",           "alien_left",
                                                 "alien_right", "friendly_bullet", "enemy_bullet"};
  return names;
}

const std::vector<int>& SpaceInvaders::minimal_action_set() const {
  static const std::vector<int> actions = {kNoop, kLeft, kRight, kFire};
  return actions;
}

void SpaceInvaders::Reset(NumpyRandomState& /*rng*/) {
  state_ = {};
  InvadersFillAliens(state_.alien_map);
}

int SpaceInvaders::Act(int action, NumpyRandomState& /*rng*/) {
  State& s = state_;
  if (s.terminal) return 0;
  int reward = 0;
  if (action == kFire && s.shot_timer == 0) {
    s.f_bullet_map[9][s.pos] = true;
    s.shot_timer = kShotCoolDown;
  } else if (action == kLeft) {
    s.pos = std::max(0, s.pos - 1);
  } else if (action == kRight) {
    s.pos = std::min(9, s.pos + 1);
  }

  for (int y = 0; y < kGridSize - 1; ++y) s.f_bullet_map[y] = s.f_bullet_map[y + 1];
  s.f_bullet_map[9].fill(false);
  for (int y = kGridSize - 1; y > 0; --y) s.e_bullet_map[y] = s.e_bullet_map[y - 1];
  s.e_bullet_map[0].fill(false);
  if (s.e_bullet_map[9][s.pos]) s.terminal = true;

  if (s.alien_map[9][s.pos]) s.terminal = true;

  if (s.alien_move_timer == 0) {
    s.alien_move_timer = std::min(InvadersCount(s.alien_map), s.enemy_move_interval);
    const bool at_edge = (s.alien_dir < 0 && InvadersColumnOccupied(s.alien_map, 0)) ||
                         (s.alien_dir > 0 && InvadersColumnOccupied(s.alien_map, 9));
    if (at_edge) {
      s.alien_dir = -s.alien_dir;
      for (int x = 0; x < kGridSize; ++x)
        if (s.alien_map[9][x]) s.terminal = true;
      const auto last_row = s.alien_map[9];
      for (int y = kGridSize - 1; y > 0; --y) s.alien_map[y] = s.alien_map[y - 1];
      s.alien_map[0] = last_row;  // row 9 wraps to row 0 (only on this terminal step)
    } else {
      InvadersMap shifted{};
      for (int y = 0; y < kGridSize; ++y)
        for (int x = 0; x < kGridSize; ++x)
          if (s.alien_map[y][x]) shifted[y][x + s.alien_dir] = true;  // never off the grid here
      s.alien_map = shifted;
    }
    if (s.alien_map[9][s.pos]) s.terminal = true;
  }

  if (s.alien_shot_timer == 0) {
    s.alien_shot_timer = kEnemyShotInterval;
    // Columns by distance d to the cannon, ties to the smaller column: pos − d before pos + d.
    // (The order a stable sort of 0..9 by |x − pos| gives, without its temporary buffer.)
    for (int d = 0; d < kGridSize; ++d) {
      const int x = InvadersNearestOccupied(s.alien_map, s.pos, d);
      if (x < 0) continue;
      int lowest = 0;
      for (int y = 0; y < kGridSize; ++y)
        if (s.alien_map[y][x]) lowest = y;
      s.e_bullet_map[lowest][x] = true;
      break;
    }
  }

  // Hits. The bullet is tested first: at most two are in flight, so that test is predictably
  // false, where the alien cells (tested first before) mispredicted on about every fourth cell.
  for (int y = 0; y < kGridSize; ++y)
    for (int x = 0; x < kGridSize; ++x)
      if (s.f_bullet_map[y][x] && s.alien_map[y][x]) {
        s.alien_map[y][x] = false;
        s.f_bullet_map[y][x] = false;
        reward += 1;
      }

  if (s.shot_timer > 0) s.shot_timer -= 1;
  s.alien_move_timer -= 1;
  s.alien_shot_timer -= 1;

  if (!InvadersAny(s.alien_map)) {
    if (ramping_ && s.enemy_move_interval > 6) {
      s.enemy_move_interval -= 1;
      s.ramp_index += 1;
    }
    InvadersFillAliens(s.alien_map);
  }
  return reward;
}

template <class SetCell>
void SpaceInvaders::Draw(SetCell set) const {
  set(9, state_.pos, 0);
  const int direction_channel = state_.alien_dir < 0 ? 2 : 3;
  for (int y = 0; y < kGridSize; ++y) {
    // The alien cells of a row are unpredictable, so they are drawn without a branch, and only in
    // the rows that hold an alien (the formation covers a few); the few bullets with a branch.
    const auto& aliens = state_.alien_map[y];
    if (std::find(aliens.begin(), aliens.end(), true) != aliens.end())
      for (int x = 0; x < kGridSize; ++x) {
        set(y, x, 1, aliens[x]);
        set(y, x, direction_channel, aliens[x]);
      }
    for (int x = 0; x < kGridSize; ++x) {
      if (state_.f_bullet_map[y][x]) set(y, x, 4);
      if (state_.e_bullet_map[y][x]) set(y, x, 5);
    }
  }
}

Grid SpaceInvaders::Observe() const {
  Grid grid(6);
  Draw(GridWriter{&grid});
  return grid;
}

void SpaceInvaders::ObserveInto(double* out) const {
  Draw(CellWriter{out, 6});
}

}  // namespace mnemo::envs::minatar

namespace mnemo::envs {

void RegisterMinAtarSpaceInvaders() {
  RegisterMinAtarGame("SpaceInvaders", [](bool ramping) -> std::unique_ptr<minatar::Game> {
    return std::make_unique<minatar::SpaceInvaders>(ramping);
  });
}

}  // namespace mnemo::envs
