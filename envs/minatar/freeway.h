// MinAtar Freeway (specs/minatar.md §4; REF@4241f24:minatar/environments/freeway.py).
//   channels  0 chicken (pos, 4); 1 car; 2..6 speed1..speed5: each car's trail cell in channel
//             1 + |speed|, at x − 1 if speed > 0 else x + 1, wrapping.
//   actions   u, d move the chicken, only when move_timer = 0 (then move_timer = 3); the others do
//             nothing. No ramping (the option is ignored).
//   cars      car i (0..7) in row i + 1: (x, timer, speed), |speed| ∈ 1..5, sign = direction.
//             Randomising: 8 draws randint[1, 6) then 8 uniforms u (u < 0.5 → left, u > 0.5 →
//             right, u = 0.5 → speed 0, §9.11); timer = |speed|. At reset every car is at x = 0;
//             later randomisations keep the positions.
//   step      chicken; pos = 0 → +1, re-randomise, pos = 9; each car: a hit sends the chicken
//             to row 9, before and after the car's move; a car moves when its timer is 0 (every
//             |speed| + 1 steps, §9.1); move_timer −= 1 if > 0; terminate_timer −= 1, terminal when
//             it goes below 0 (step 2501, §9.2).
//   reward    +1 per crossing. Termination: only the clock.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "envs/minatar/game.h"

namespace mnemo::envs::minatar {

class Freeway : public Game {
 public:
  static constexpr int kPlayerSpeed = 3;
  static constexpr int kTimeLimit = 2500;

  struct Car {
    int x = 0, y = 0, timer = 0, speed = 0;
  };
  struct State {
    std::array<Car, 8> cars{};
    int pos = 9;
    int move_timer = kPlayerSpeed;
    int terminate_timer = kTimeLimit;
    bool terminal = false;
  };

  explicit Freeway(bool ramping = true) { (void)ramping; }

  std::string name() const override { return "freeway"; }
  std::string id_name() const override { return "Freeway"; }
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
  void RandomizeCars(NumpyRandomState& rng, bool initial);
  State state_;
};

}  // namespace mnemo::envs::minatar
