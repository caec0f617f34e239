// MinAtar Asterix (specs/minatar.md §2; REF@4241f24:minatar/environments/asterix.py).
//   channels  0 player; 1 enemy; 2 trail (the cell behind each entity, if on the grid); 3 gold.
//   actions   l, r, u, d move the player (rows 1..8); n, f do nothing.
//   state     slot i (0..7) holds at most one entity, in row i + 1. Reset makes no draws.
//   step      spawn when spawn_timer = 0 (u1 < 0.5 → moving right from x 0, else left from x 9;
//             u2 < 1/3 → gold; k ~ randint[0, #empty) picks the empty slot, no draw if there is
//             none or one), re-armed to spawn_speed even if no slot was free; player; contact
//             (gold +1 and removed, enemy → terminal); entities move when move_timer = 0, leaving
//             the grid empties the slot, contact again; timers −1; ramping: after ramp_timer runs
//             from 100 down past 0, move_speed −1 on odd ramp_index, spawn_speed −1, ramp_index +1
//             (while either interval exceeds 1).
//   reward    +1 per gold. Termination: contact with an enemy.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/game.h"

namespace mnemo::envs::minatar {

class Asterix : public Game {
 public:
  static constexpr int kRampInterval = 100;
  static constexpr int kInitSpawnSpeed = 10;
  static constexpr int kInitMoveInterval = 5;

  struct Entity {
    int x = 0, y = 0;
    bool moves_right = false;
    bool is_gold = false;
  };
  struct State {
    int player_x = 5, player_y = 5;
    std::array<std::optional<Entity>, 8> entities{};  // slot i is row i + 1
    int spawn_speed = kInitSpawnSpeed, spawn_timer = kInitSpawnSpeed;
    int move_speed = kInitMoveInterval, move_timer = kInitMoveInterval;
    int ramp_timer = kRampInterval;
    int ramp_index = 0;
    bool terminal = false;
  };

  explicit Asterix(bool ramping = true) : ramping_(ramping) {}

  std::string name() const override { return "asterix"; }
  std::string id_name() const override { return "Asterix"; }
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
  void Spawn(NumpyRandomState& rng);
  // The contact rule for slot i: gold → emptied, +1; enemy → terminal.
  int Contact(std::size_t slot);
  bool ramping_;
  State state_;
};

}  // namespace mnemo::envs::minatar
