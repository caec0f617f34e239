#include "envs/minatar/breakout.h"

#include <algorithm>

#include "envs/builtin_envs.h"
#include "envs/minatar/minatar_env.h"

namespace mnemo::envs::minatar {
namespace {

constexpr int kBreakoutDx[4] = {-1, 1, 1, -1};
constexpr int kBreakoutDy[4] = {-1, -1, 1, 1};
constexpr int kBreakoutMirrorH[4] = {1, 0, 3, 2};
constexpr int kBreakoutMirrorV[4] = {3, 2, 1, 0};
constexpr int kBreakoutReverse[4] = {2, 3, 0, 1};

void BreakoutFillBricks(std::array<std::array<bool, kGridSize>, kGridSize>& bricks) {
  for (int y = 1; y <= 3; ++y)
    for (int x = 0; x < kGridSize; ++x) bricks[y][x] = true;
}

bool BreakoutAnyBrick(const std::array<std::array<bool, kGridSize>, kGridSize>& bricks) {
  for (const auto& row : bricks)
    for (bool b : row)
      if (b) return true;
  return false;
}

}  // namespace

const std::vector<std::string>& Breakout::channel_names() const {
  static const std::vector<std::string> names = {"paddle", "ball", "trail", "brick"};
  return names;
}

const std::vector<int>& Breakout::minimal_action_set() const {
  static const std::vector<int> actions = {kNoop, kLeft, kRight};
  return actions;
}

void Breakout::Reset(NumpyRandomState& rng) {
  state_ = {};
  state_.ball_y = 3;
  if (rng.RandInt(0, 2) == 0) {
    state_.ball_x = 0;
    state_.ball_dir = 2;
  } else {
    state_.ball_x = 9;
    state_.ball_dir = 3;
  }
  state_.pos = 4;
  BreakoutFillBricks(state_.brick_map);
  state_.strike = false;
  state_.last_x = state_.ball_x;
  state_.last_y = state_.ball_y;
  state_.terminal = false;
}

int Breakout::Act(int action, NumpyRandomState& /*rng*/) {
  State& s = state_;
  if (s.terminal) return 0;
  int reward = 0;
  if (action == kLeft) s.pos = std::max(0, s.pos - 1);
  if (action == kRight) s.pos = std::min(9, s.pos + 1);

  s.last_x = s.ball_x;
  s.last_y = s.ball_y;
  int nx = s.ball_x + kBreakoutDx[s.ball_dir];
  int ny = s.ball_y + kBreakoutDy[s.ball_dir];
  if (nx < 0 || nx > 9) {
    nx = std::clamp(nx, 0, 9);
    s.ball_dir = kBreakoutMirrorH[s.ball_dir];
  }
  bool touched_brick = false;
  if (ny < 0) {
    ny = 0;
    s.ball_dir = kBreakoutMirrorV[s.ball_dir];
  } else if (s.brick_map[ny][nx]) {
    touched_brick = true;
    if (!s.strike) {
      reward += 1;
      s.strike = true;
      s.brick_map[ny][nx] = false;
      ny = s.last_y;
      s.ball_dir = kBreakoutMirrorV[s.ball_dir];
    }
  } else if (ny == 9) {
    if (!BreakoutAnyBrick(s.brick_map)) BreakoutFillBricks(s.brick_map);
    if (s.last_x == s.pos) {
      s.ball_dir = kBreakoutMirrorV[s.ball_dir];
      ny = s.last_y;
    } else if (nx == s.pos) {
      s.ball_dir = kBreakoutReverse[s.ball_dir];
      ny = s.last_y;
    } else {
      s.terminal = true;
    }
  }
  if (!touched_brick) s.strike = false;
  s.ball_x = nx;
  s.ball_y = ny;
  return reward;
}

template <class SetCell>
void Breakout::Draw(SetCell set) const {
  set(9, state_.pos, 0);
  set(state_.ball_y, state_.ball_x, 1);
  set(state_.last_y, state_.last_x, 2);
  for (int y = 0; y < kGridSize; ++y)
    for (int x = 0; x < kGridSize; ++x) set(y, x, 3, state_.brick_map[y][x]);
}

Grid Breakout::Observe() const {
  Grid grid(4);
  Draw(GridWriter{&grid});
  return grid;
}

void Breakout::ObserveInto(double* out) const {
  Draw(CellWriter{out, 4});
}

}  // namespace mnemo::envs::minatar

namespace mnemo::envs {

void RegisterMinAtarBreakout() {
  RegisterMinAtarGame("Breakout", [](bool ramping) -> std::unique_ptr<minatar::Game> {
    return std::make_unique<minatar::Breakout>(ramping);
  });
}

}  // namespace mnemo::envs
