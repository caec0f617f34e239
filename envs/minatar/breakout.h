// MinAtar Breakout (specs/minatar.md §3; REF@4241f24:minatar/environments/breakout.py).
//   channels  0 paddle (9, pos); 1 ball; 2 trail = the ball's cell at the start of the last step;
//             3 brick.
//   actions   l, r move the paddle; n, u, d, f do nothing. No ramping (the option is ignored).
//   reset     ball_y = 3; k ~ randint[0, 2): k = 0 → ball_x 0, dir down-right; k = 1 → ball_x 9,
//             dir down-left. pos 4, bricks in rows 1..3 (30), strike false, trail = ball.
//   step      paddle; last = ball; tentative cell = ball + delta(dir); side walls clamp and mirror
//             H; then the first of (a) top wall → V, (b) a brick → if not strike: +1, strike,
//             remove it, stay in the old row, V (if strike: the ball enters the brick, §9.6),
//             (c) paddle row → refill if no bricks left, then last_x = pos → V, nx = pos → F,
//             else terminal; strike clears on a step that touched no brick.
//   reward    +1 per brick (at most 1 per step). Termination: the ball reaches row 9 unreturned.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "envs/minatar/game.h"

namespace mnemo::envs::minatar {

class Breakout : public Game {
 public:
  // Directions (dx, dy): 0 up-left (−1, −1), 1 up-right (+1, −1), 2 down-right (+1, +1),
  // 3 down-left (−1, +1).
  struct State {
    int ball_x = 0, ball_y = 3, ball_dir = 2;
    int pos = 4;
    std::array<std::array<bool, kGridSize>, kGridSize> brick_map{};  // [y][x]
    bool strike = false;
    int last_x = 0, last_y = 3;
    bool terminal = false;
  };

  explicit Breakout(bool ramping = true) { (void)ramping; }

  std::string name() const override { return "breakout"; }
  std::string id_name() const override { return "Breakout"; }
  const std::vector<std::string>& channel_names() const override;
  const std::vector<int>& minimal_action_set() const override;

  void Reset(NumpyRandomState& rng) override;
  int Act(int action, NumpyRandomState& rng) override;
  bool terminal() const override { return state_.terminal; }
  Grid Observe() const override;
  void ObserveInto(double* out) const override;

  const State& state() const { return state_; }
  State& mutable_state() { return state_; }

 private:
  // Calls set(y, x, c), or set(y, x, c, on) over a 10×10 map, for every set bit of the grid (for
  // Observe and ObserveInto; the writers are in game.h).
  template <class SetCell>
  void Draw(SetCell set) const;
  State state_;
};

}  // namespace mnemo::envs::minatar
