// The common frame of the five MinAtar games (specs/minatar.md §1; Young & Tian 2019,
// arXiv:1903.03176). A Game is the reference's per-game `Env`: the rules, the state and the
// observation grid, drawing from the stream it is handed, with no sticky actions (those belong to
// the wrapper, envs/minatar/minatar_env.h).
//   grid        10×10×C booleans indexed [y][x][channel]; y is the row (0 at the top), x the
//               column (0 at the left). Flattened with the channel fastest: index (10·y + x)·C + c,
//               the order of the spec's §7 hashes.
//   actions     the full set 0 n, 1 l, 2 u, 3 r, 4 d, 5 f (§1.1); an action that means nothing in a
//               game does nothing.
//   Act(a)      one step (one frame, no frame skip) → the reward; once terminal, returns 0 and
//               changes nothing until Reset.
//   Observe()   the grid as a Grid (tests, `mnemo env`); ObserveInto(out) writes the same grid as
//               0.0/1.0 doubles straight into the env's observation vector, the step path's form
//               (no Grid to allocate, no byte-by-byte conversion). Each game draws both through one
//               private template Draw(set) that calls set(y, x, c) for every set bit, so the two
//               cannot disagree.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/numpy_random.h"

namespace mnemo::envs::minatar {

inline constexpr int kGridSize = 10;

enum Action : int { kNoop = 0, kLeft = 1, kUp = 2, kRight = 3, kDown = 4, kFire = 5 };
inline constexpr int kNumActions = 6;

// The observation: 10×10×C bits, stored [y][x][c] with c fastest.
class Grid {
 public:
  explicit Grid(int channels)
      : channels_(channels), bits_(static_cast<std::size_t>(kGridSize * kGridSize * channels), 0) {}

  int channels() const { return channels_; }
  void Set(int y, int x, int c) { bits_[Index(y, x, c)] = 1; }
  bool Get(int y, int x, int c) const { return bits_[Index(y, x, c)] != 0; }
  const std::vector<std::uint8_t>& bits() const { return bits_; }
  int Count() const;             // set bits in every channel
  int Count(int channel) const;  // set bits in one channel

 private:
  std::size_t Index(int y, int x, int c) const {
    return static_cast<std::size_t>((y * kGridSize + x) * channels_ + c);
  }
  int channels_;
  std::vector<std::uint8_t> bits_;
};

class Game {
 public:
  virtual ~Game() = default;

  // The reference's env_name ("breakout") and the id's name ("Breakout").
  virtual std::string name() const = 0;
  virtual std::string id_name() const = 0;
  virtual const std::vector<std::string>& channel_names() const = 0;
  // Full-set indices, in the reference's order (§1.1).
  virtual const std::vector<int>& minimal_action_set() const = 0;

  virtual void Reset(NumpyRandomState& rng) = 0;
  virtual int Act(int action, NumpyRandomState& rng) = 0;
  virtual bool terminal() const = 0;
  virtual Grid Observe() const = 0;  // the reference's state()
  // The same grid into `out`: 100·C doubles, all 0.0 on entry; 1.0 is written at index
  // (10·y + x)·C + c of every set bit, nothing else is touched.
  virtual void ObserveInto(double* out) const = 0;
  // ramp_index for Asterix, Seaquest and Space Invaders; none for Breakout and Freeway.
  virtual std::optional<int> difficulty_ramp() const { return std::nullopt; }

  int num_channels() const { return static_cast<int>(channel_names().size()); }
};

// The set of Draw for ObserveInto, inlined into the game's Draw. set(y, x, c) sets a bit;
// set(y, x, c, on) sets it only when `on`, used for the 10×10 maps (bricks, aliens, bullets):
// max(v, on) is the same OR on 0.0/1.0 without a branch, which such maps mispredict.
struct CellWriter {
  double* out;
  int channels;
  void operator()(int y, int x, int c) const { out[(y * kGridSize + x) * channels + c] = 1.0; }
  void operator()(int y, int x, int c, bool on) const {
    double& v = out[(y * kGridSize + x) * channels + c];
    v = std::max(v, on ? 1.0 : 0.0);
  }
};

// The set of Draw for Observe.
struct GridWriter {
  Grid* grid;
  void operator()(int y, int x, int c) const { grid->Set(y, x, c); }
  void operator()(int y, int x, int c, bool on) const {
    if (on) grid->Set(y, x, c);
  }
};

inline int Grid::Count() const {
  int n = 0;
  for (std::uint8_t b : bits_) n += b;
  return n;
}

inline int Grid::Count(int channel) const {
  int n = 0;
  for (std::size_t i = static_cast<std::size_t>(channel); i < bits_.size();
       i += static_cast<std::size_t>(channels_))
    n += bits_[i];
  return n;
}

}  // namespace mnemo::envs::minatar
