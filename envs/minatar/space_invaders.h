// MinAtar Space Invaders (specs/minatar.md §6; REF@4241f24:minatar/environments/space_invaders.py).
//   channels  0 cannon (9, pos); 1 alien; 2 alien_left (= 1 while the formation moves left);
//             3 alien_right (= 1 while it moves right); 4 friendly_bullet; 5 enemy_bullet.
//   actions   f fires when shot_timer = 0 (cool-down 5); l, r move the cannon; the others do
//             nothing. The game makes no random draws (only the sticky actions are random).
//   step      fire/move; friendly bullets up, enemy bullets down (one at the cannon → terminal);
//             an alien at the cannon → terminal; when alien_move_timer = 0: re-armed to
//             min(#aliens, enemy_move_interval), the formation reverses and descends (row 9 wraps;
//             an alien in row 9 → terminal) at the edge, else shifts one column; the alien shot
//             every 10 steps from the lowest alien of the column nearest the cannon (ties to the
//             smaller column); hits (alien ∧ bullet cells, after all motion, §9.7); timers −1; an
//             empty board refills rows 0..3 × columns 2..7, ramping the interval (12 → 6).
//   reward    +1 per alien hit. Termination: an enemy bullet or an alien on the cannon, or the
//             formation descending with an alien in row 9.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/game.h"

namespace mnemo::envs::minatar {

class SpaceInvaders : public Game {
 public:
  static constexpr int kShotCoolDown = 5;
  static constexpr int kEnemyMoveInterval = 12;
  static constexpr int kEnemyShotInterval = 10;

  using Map = std::array<std::array<bool, kGridSize>, kGridSize>;  // [y][x]
  struct State {
    int pos = 5;
    Map f_bullet_map{}, e_bullet_map{}, alien_map{};
    int alien_dir = -1;  // −1 left, +1 right
    int enemy_move_interval = kEnemyMoveInterval;
    int alien_move_timer = kEnemyMoveInterval;
    int alien_shot_timer = kEnemyShotInterval;
    int ramp_index = 0;
    int shot_timer = 0;
    bool terminal = false;
  };

  explicit SpaceInvaders(bool ramping = true) : ramping_(ramping) {}

  std::string name() const override { return "space_invaders"; }
  std::string id_name() const override { return "SpaceInvaders"; }
  const std::vector<std::string>& channel_names() const override;
  const std::vector<int>& minimal_action_set() const override;

  void Reset(NumpyRandomState& rng) override;
  int Act(int action, NumpyRandomState& rng) override;
  bool terminal() const override { return state_.terminal; }
  Grid Observe() const override;
  void ObserveInto(double* out) const override;
  std::optional<int> difficulty_ramp() const override { return state_.ramp_index; }

  const State& state() const { return state_; }
  State& mutable_state() { return state_; }

 private:
  // Calls set(y, x, c), or set(y, x, c, on) over a 10×10 map, for every set bit of the grid (for
  // Observe and ObserveInto; the writers are in game.h).
  template <class SetCell>
  void Draw(SetCell set) const;
  bool ramping_;
  State state_;
};

}  // namespace mnemo::envs::minatar
