#include "envs/minatar/seaquest.h"

#include <algorithm>
#include <utility>

#include "envs/builtin_envs.h"
#include "envs/minatar/minatar_env.h"

namespace mnemo::envs::minatar {
namespace {

bool SeaquestOffGrid(int x) {
  return x < 0 || x > 9;
}

int SeaquestStep(bool moves_right) {
  return moves_right ? 1 : -1;
}

// Index of the oldest item of `items` on (x, y), or −1.
template <class T>
int SeaquestOldestAt(const std::vector<T>& items, int x, int y) {
  for (std::size_t i = 0; i < items.size(); ++i)
    if (items[i].x == x && items[i].y == y) return static_cast<int>(i);
  return -1;
}

template <class T>
void SeaquestErase(std::vector<T>& items, int index) {
  items.erase(items.begin() + index);
}

}  // namespace

const std::vector<std::string>& Seaquest::channel_names() const {
  static const std::vector<std::string> names = {
      "sub_front",  "sub_back",  "friendly_bullet", "trail",       "enemy_bullet",
      "enemy_fish", "enemy_sub", "oxygen_guage",    "diver_guage", "diver"};
  return names;
}

const std::vector<int>& Seaquest::minimal_action_set() const {
  static const std::vector<int> actions = {kNoop, kLeft, kUp, kRight, kDown, kFire};
  return actions;
}

void Seaquest::Reset(NumpyRandomState& /*rng*/) {
  // A fresh State whose lists are empty but keep their capacity, so that no episode regrows them.
  State fresh;
  const auto recycle = [](auto& from, auto& to) {
    from.clear();
    to = std::move(from);
  };
  recycle(state_.f_bullets, fresh.f_bullets);
  recycle(state_.e_bullets, fresh.e_bullets);
  recycle(state_.e_fish, fresh.e_fish);
  recycle(state_.e_subs, fresh.e_subs);
  recycle(state_.divers, fresh.divers);
  state_ = std::move(fresh);
}

void Seaquest::SpawnEnemy(NumpyRandomState& rng) {
  State& s = state_;
  const bool moves_right = rng.RandomSample() < 0.5;
  const int x = moves_right ? 0 : 9;
  const bool is_sub = rng.RandomSample() < 1.0 / 3.0;
  const int y = static_cast<int>(rng.RandInt(1, 9));
  for (const Mover& fish : s.e_fish)
    if (fish.y == y && fish.moves_right != moves_right) return;
  for (const Sub& sub : s.e_subs)
    if (sub.y == y && sub.moves_right != moves_right) return;
  if (is_sub)
    s.e_subs.push_back({x, y, moves_right, s.move_speed, kEnemyShotInterval});
  else
    s.e_fish.push_back({x, y, moves_right, s.move_speed});
}

void Seaquest::SpawnDiver(NumpyRandomState& rng) {
  const bool moves_right = rng.RandomSample() < 0.5;
  const int x = moves_right ? 0 : 9;
  const int y = static_cast<int>(rng.RandInt(1, 9));
  state_.divers.push_back({x, y, moves_right, kDiverMoveInterval});
}

int Seaquest::Surface() {
  State& s = state_;
  s.surface = true;
  int reward = 0;
  if (s.diver_count == 6) {
    s.diver_count = 0;
    reward = s.oxygen * 10 / kMaxOxygen;
  }
  s.oxygen = kMaxOxygen;
  s.diver_count -= 1;  // also right after a full rescue: −1 (§9.3)
  if (ramping_ && (s.e_spawn_speed > 1 || s.move_speed > 2)) {
    if (s.move_speed > 2 && s.ramp_index % 2 == 1) s.move_speed -= 1;
    if (s.e_spawn_speed > 1) s.e_spawn_speed -= 1;
    s.ramp_index += 1;
  }
  return reward;
}

int Seaquest::Act(int action, NumpyRandomState& rng) {
  State& s = state_;
  if (s.terminal) return 0;
  int reward = 0;

  if (s.e_spawn_timer == 0) {
    SpawnEnemy(rng);
    s.e_spawn_timer = s.e_spawn_speed;
  }
  if (s.d_spawn_timer == 0) {
    SpawnDiver(rng);
    s.d_spawn_timer = kDiverSpawnSpeed;
  }

  if (action == kFire && s.shot_timer == 0) {
    s.f_bullets.push_back({s.sub_x, s.sub_y, s.sub_faces_right});
    s.shot_timer = kShotCoolDown;
  } else if (action == kLeft) {
    s.sub_x = std::max(0, s.sub_x - 1);
    s.sub_faces_right = false;
  } else if (action == kRight) {
    s.sub_x = std::min(9, s.sub_x + 1);
    s.sub_faces_right = true;
  } else if (action == kUp) {
    s.sub_y = std::max(0, s.sub_y - 1);
  } else if (action == kDown) {
    s.sub_y = std::min(8, s.sub_y + 1);
  }

  // Friendly bullets, newest first.
  for (int i = static_cast<int>(s.f_bullets.size()) - 1; i >= 0; --i) {
    Bullet& b = s.f_bullets[static_cast<std::size_t>(i)];
    b.x += SeaquestStep(b.moves_right);
    if (SeaquestOffGrid(b.x)) {
      SeaquestErase(s.f_bullets, i);
      continue;
    }
    if (const int fish = SeaquestOldestAt(s.e_fish, b.x, b.y); fish >= 0) {
      SeaquestErase(s.e_fish, fish);
      SeaquestErase(s.f_bullets, i);
      reward += 1;
    } else if (const int sub = SeaquestOldestAt(s.e_subs, b.x, b.y); sub >= 0) {
      SeaquestErase(s.e_subs, sub);
      SeaquestErase(s.f_bullets, i);
      reward += 1;
    }
  }

  // Divers, newest first.
  for (int i = static_cast<int>(s.divers.size()) - 1; i >= 0; --i) {
    Mover& d = s.divers[static_cast<std::size_t>(i)];
    if (OnSub(d.x, d.y) && s.diver_count < 6) {
      SeaquestErase(s.divers, i);
      s.diver_count += 1;
      continue;
    }
    if (d.move_timer == 0) {
      d.move_timer = kDiverMoveInterval;
      d.x += SeaquestStep(d.moves_right);
      if (SeaquestOffGrid(d.x)) {
        SeaquestErase(s.divers, i);
      } else if (OnSub(d.x, d.y) && s.diver_count < 6) {
        SeaquestErase(s.divers, i);
        s.diver_count += 1;
      }
    } else {
      d.move_timer -= 1;
    }
  }

  // Enemy subs, newest first; one destroyed or gone off the grid still fires this step (§9.4).
  for (int i = static_cast<int>(s.e_subs.size()) - 1; i >= 0; --i) {
    Sub sub = s.e_subs[static_cast<std::size_t>(i)];  // a copy: it may be erased below
    bool kept = true;
    if (OnSub(sub.x, sub.y)) s.terminal = true;
    if (sub.move_timer == 0) {
      sub.move_timer = s.move_speed;
      sub.x += SeaquestStep(sub.moves_right);
      if (SeaquestOffGrid(sub.x)) {
        kept = false;
      } else if (OnSub(sub.x, sub.y)) {
        s.terminal = true;
      } else if (const int b = SeaquestOldestAt(s.f_bullets, sub.x, sub.y); b >= 0) {
        SeaquestErase(s.f_bullets, b);
        kept = false;
        reward += 1;
      }
    } else {
      sub.move_timer -= 1;
    }
    if (sub.shot_timer == 0) {
      sub.shot_timer = kEnemyShotInterval;
      s.e_bullets.push_back({sub.x, sub.y, sub.moves_right});
    } else {
      sub.shot_timer -= 1;
    }
    if (kept)
      s.e_subs[static_cast<std::size_t>(i)] = sub;
    else
      SeaquestErase(s.e_subs, i);
  }

  // Enemy bullets, newest first (those fired above included).
  for (int i = static_cast<int>(s.e_bullets.size()) - 1; i >= 0; --i) {
    Bullet& b = s.e_bullets[static_cast<std::size_t>(i)];
    if (OnSub(b.x, b.y)) s.terminal = true;
    b.x += SeaquestStep(b.moves_right);
    if (SeaquestOffGrid(b.x)) {
      SeaquestErase(s.e_bullets, i);
    } else if (OnSub(b.x, b.y)) {
      s.terminal = true;
    }
  }

  // Fish, newest first.
  for (int i = static_cast<int>(s.e_fish.size()) - 1; i >= 0; --i) {
    Mover& fish = s.e_fish[static_cast<std::size_t>(i)];
    if (OnSub(fish.x, fish.y)) s.terminal = true;
    if (fish.move_timer == 0) {
      fish.move_timer = s.move_speed;
      fish.x += SeaquestStep(fish.moves_right);
      if (SeaquestOffGrid(fish.x)) {
        SeaquestErase(s.e_fish, i);
      } else if (OnSub(fish.x, fish.y)) {
        s.terminal = true;
      } else if (const int b = SeaquestOldestAt(s.f_bullets, fish.x, fish.y); b >= 0) {
        SeaquestErase(s.f_bullets, b);
        SeaquestErase(s.e_fish, i);
        reward += 1;
      }
    } else {
      fish.move_timer -= 1;
    }
  }

  if (s.e_spawn_timer > 0) s.e_spawn_timer -= 1;
  if (s.d_spawn_timer > 0) s.d_spawn_timer -= 1;
  if (s.shot_timer > 0) s.shot_timer -= 1;

  if (s.oxygen <= 0) s.terminal = true;
  if (s.sub_y > 0) {
    s.oxygen -= 1;
    s.surface = false;
  } else if (!s.surface) {
    if (s.diver_count == 0)
      s.terminal = true;
    else
      reward += Surface();
  }
  return reward;
}

template <class SetCell>
void Seaquest::Draw(SetCell set) const {
  const State& s = state_;
  set(s.sub_y, s.sub_x, 0);
  const int back_x = s.sub_faces_right ? s.sub_x - 1 : s.sub_x + 1;
  if (!SeaquestOffGrid(back_x)) set(s.sub_y, back_x, 1);
  for (const Bullet& b : s.f_bullets) set(b.y, b.x, 2);
  for (const Bullet& b : s.e_bullets) set(b.y, b.x, 4);
  const auto trail = [&set](int x, int y, bool moves_right) {
    const int tx = moves_right ? x - 1 : x + 1;
    if (!SeaquestOffGrid(tx)) set(y, tx, 3);
  };
  for (const Mover& fish : s.e_fish) {
    set(fish.y, fish.x, 5);
    trail(fish.x, fish.y, fish.moves_right);
  }
  for (const Sub& sub : s.e_subs) {
    set(sub.y, sub.x, 6);
    trail(sub.x, sub.y, sub.moves_right);
  }
  const int oxygen_cells = std::max(0, s.oxygen) * 10 / kMaxOxygen;
  for (int x = 0; x < oxygen_cells; ++x) set(9, x, 7);
  for (int x = 9 - s.diver_count; x <= 8 && s.diver_count > 0; ++x) set(9, x, 8);
  for (const Mover& d : s.divers) {
    set(d.y, d.x, 9);
    trail(d.x, d.y, d.moves_right);
  }
}

Grid Seaquest::Observe() const {
  Grid grid(10);
  Draw(GridWriter{&grid});
  return grid;
}

void Seaquest::ObserveInto(double* out) const {
  Draw(CellWriter{out, 10});
}

}  // namespace mnemo::envs::minatar

namespace mnemo::envs {

void RegisterMinAtarSeaquest() {
  RegisterMinAtarGame("Seaquest", [](bool ramping) -> std::unique_ptr<minatar::Game> {
    return std::make_unique<minatar::Seaquest>(ramping);
  });
}

}  // namespace mnemo::envs
