// MinAtar Seaquest (specs/minatar.md §5; REF@4241f24:minatar/environments/seaquest.py).
//   channels  0 sub_front; 1 sub_back; 2 friendly_bullet; 3 trail (behind every fish, enemy sub
//             and diver); 4 enemy_bullet; 5 enemy_fish; 6 enemy_sub; 7 oxygen_guage (row 9,
//             floor(max(0, oxygen)·10/200) cells from column 0); 8 diver_guage (row 9, columns
//             9 − d..8, none when d ≤ 0); 9 diver. Names spelled as in the reference.
//   actions   all six: f fires when shot_timer = 0 (cool-down 5); l, r move and set the facing;
//             u, d move (rows 0..8).
//   step      enemy spawn every e_spawn_speed steps (u1 direction, u2 < 1/3 → sub, row ~
//             randint[1, 9); refused if a fish or sub in that row moves the other way); diver spawn
//             every 30 steps (u direction, row randint[1, 9)); player; friendly bullets, divers,
//             enemy subs (which fire every 11 steps, even when destroyed or off the grid that step,
//             §9.4), enemy bullets, fish, each list newest first; timers; oxygen ≤ 0 → terminal;
//             below row 0 oxygen −1; arriving in row 0: no divers → terminal, else a surfacing.
//   surfacing surface; 6 divers → diver_count 0 and reward floor(oxygen·10/200); oxygen 200;
//             diver_count −1 (so a full rescue leaves −1, §9.3); ramp (move_speed −1 on odd
//             ramp_index while > 2, e_spawn_speed −1 while > 1).
//   reward    +1 per enemy shot, plus the rescue bonus. Termination: contact with an enemy sub,
//             fish or enemy bullet; oxygen exhausted; surfacing with no diver. Row 0 is safe
//             (§9.5).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/game.h"

namespace mnemo::envs::minatar {

class Seaquest : public Game {
 public:
  static constexpr int kMaxOxygen = 200;
  static constexpr int kInitSpawnSpeed = 20;
  static constexpr int kDiverSpawnSpeed = 30;
  static constexpr int kInitMoveInterval = 5;
  static constexpr int kShotCoolDown = 5;
  static constexpr int kEnemyShotInterval = 10;
  static constexpr int kDiverMoveInterval = 5;

  struct Bullet {
    int x = 0, y = 0;
    bool moves_right = false;
  };
  struct Mover {  // a fish or a diver
    int x = 0, y = 0;
    bool moves_right = false;
    int move_timer = 0;
  };
  struct Sub {
    int x = 0, y = 0;
    bool moves_right = false;
    int move_timer = 0, shot_timer = 0;
  };
  struct State {
    int oxygen = kMaxOxygen;
    int diver_count = 0;
    int sub_x = 5, sub_y = 0;
    bool sub_faces_right = false;
    std::vector<Bullet> f_bullets, e_bullets;
    std::vector<Mover> e_fish;
    std::vector<Sub> e_subs;
    std::vector<Mover> divers;
    int e_spawn_speed = kInitSpawnSpeed, e_spawn_timer = kInitSpawnSpeed;
    int d_spawn_timer = kDiverSpawnSpeed;
    int move_speed = kInitMoveInterval;
    int ramp_index = 0;
    int shot_timer = 0;
    bool surface = true;
    bool terminal = false;
  };

  explicit Seaquest(bool ramping = true) : ramping_(ramping) {}

  std::string name() const override { return "seaquest"; }
  std::string id_name() const override { return "Seaquest"; }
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
  void SpawnEnemy(NumpyRandomState& rng);
  void SpawnDiver(NumpyRandomState& rng);
  int Surface();
  bool OnSub(int x, int y) const { return x == state_.sub_x && y == state_.sub_y; }
  bool ramping_;
  State state_;
};

}  // namespace mnemo::envs::minatar
