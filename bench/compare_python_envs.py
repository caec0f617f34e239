#!/usr/bin/python3
"""Env steps/s of the five MinAtar games and of MPE simple_spread: the original Python code
against mnemo's C++ ports (bench/env_speed_bench.cc), one env on one thread, the same actions.

The originals are run from source directories the user passes; nothing of theirs is in mnemo:
  --minatar-src DIR   a checkout of kenjyoung/MinAtar (DIR/minatar/environment.py, the games in
                      DIR/minatar/environments/); v1.0.13 or later (the draws the C++ port
                      follows, specs/minatar.md §9).
  --mpe-src DIR       a checkout of marlbenchmark/on-policy (DIR/onpolicy/envs/mpe/MPE_env.py,
                      environment.py, scenarios/simple_spread.py, core.py, scenario.py).
  --mpe-core-src DIR  a checkout of openai/multiagent-particle-envs (DIR/multiagent/core.py,
                      scenario.py), used only for the files the --mpe-src tree lacks.
The figures in the README came from these files (fetched to a directory ORIGINALS outside this repository):
kenjyoung/MinAtar minatar/environment.py @42741e5 and minatar/environments/*.py @6fbf090 (the
v1.0.15 rules: 100 episodes of specs/minatar.md §7 Protocol B give its step and return totals);
marlbenchmark/on-policy onpolicy/envs/mpe/{MPE_env,environment,scenarios/simple_spread}.py
@88cbade (its core.py and scenario.py were not available); openai/multiagent-particle-envs
multiagent/core.py @72b8d73 and multiagent/scenario.py @570e777.

How to reproduce (Debian: apt-get install python3-numpy; run with /usr/bin/python3):
  cmake --preset default && ninja -C build env_speed_bench       # Release, -O2
  /usr/bin/python3 bench/compare_python_envs.py build/bench/env_speed_bench \\
      --minatar-src ORIGINALS/MinAtar --mpe-src ORIGINALS/on-policy \\
      --mpe-core-src ORIGINALS/multiagent-particle-envs
Prefix the last command with /work/tools/quiet_run.sh (if present) on a shared machine.

What is measured. Both sides replay one fixed action sequence per task (splitmix64 seeded with
2026, written to files that the C++ binary reads through MNEMO_ENV_SPEED_MINATAR_ACTIONS /
MNEMO_ENV_SPEED_SPREAD_ACTIONS; MinAtar 20000 full-set actions next() mod 6, simple_spread 5000
steps of 3 x (next() mod 5)). A pass is the training loop's: seed(S) and reset, one step per
action, reset (the stream carries on) whenever the episode ends.
  MinAtar        minatar.Environment(game) with its defaults (sticky_action_prob 0.1,
                 difficulty_ramping True); "step" = env.act(a); "+obs" = env.act(a) then
                 env.state() copied into a float32 array. C++: MinAtar/<Name>-v0, Env::Step
                 (which always builds the observation) / Env::Step plus a float32 copy.
  simple_spread  MPEEnv(args) with the MAPPO script's args (3 agents, 3 landmarks, episode 25),
                 actions one-hot as the MAPPO runner sends them, reset when all agents are done;
                 "+obs" also copies the 3 x 18 observations into a float32 array.
Times are CPU times of the process (time.process_time; Google Benchmark's items_per_second, which
divides by CPU time), so a busy machine skews them less than wall time. Each repetition runs every
Python pass, then the C++ binary once; the ratio of a repetition uses that repetition's two
figures, and the table gives the medians (steps/s of each side, and the median of the ratios).

A second table is a diagnostic of the C++ MinAtar side: BM_MinAtarGame (the wrapper's sticky draw
and Game::Act on the env's own game and stream, no validation and no observation, which is what
the original's act() does) and BM_MinAtarGameObs (plus Game::ObserveInto into a reused buffer,
copied as float32), against act() and act() + state(). It shows how much of Env::Step is the game
and how much the observation.

Agreement check (so both sides do the same work): one untimed pass per task on a fresh env
computes steps, episodes ended, the total reward (simple_spread: the shared reward) and the sum of
every entry of every post-step observation; the C++ binary reports the same numbers in its label.
MinAtar must agree exactly, simple_spread to a relative 1e-9. The exit status is 1 when they
disagree, 2 when a median ratio of the first table is below --min-ratio (50), 0 otherwise.

Shims. Imports the originals need that Debian's python3-numpy does not give, none of which
touches a rule of the games or of the physics:
  * `minatar` is made a bare package, so its __init__.py (which imports minatar.gym and so
    gymnasium) is not run; minatar.environment and minatar.environments.* are the original files.
  * `gym` (imported by on-policy's environment.py for gym.Env, spaces.Discrete/Box/Tuple and
    EnvSpec) is a minimal stand-in: plain classes holding their constructor arguments.
  * `onpolicy`, `onpolicy.envs`, `onpolicy.envs.mpe` are bare packages (their __init__.py files,
    which the MPE code does not need, are not run); `onpolicy.envs.mpe.multi_discrete` is a
    stand-in class when the file is absent (Spread's agents are silent, so environment.py only
    uses it in isinstance); `onpolicy.envs.mpe.scenarios.load(name)` imports scenarios/<name>
    when the package's __init__.py is absent.
When on-policy's core.py / scenario.py are absent, openai's are used with what MAPPO's versions
have for Spread (the script prints each change it applies):
  * World.assign_agent_colors / assign_landmark_colors, which simple_spread.py calls: colours
    only (used by neither the dynamics nor the observation), no random draws.
  * BaseScenario.info: MPE_env.py passes scenario.info, which simple_spread.py does not define;
    the stand-in returns {} (no 'fail' entry).
  * World.damping 0.25 where an old openai core.py still has 1.0. This one does change the
    physics of that file: it gives the value of openai's later core.py and of MAPPO's
    (specs/mpe-mappo.md §A1), which mnemo's port follows; without it the two sides would not
    agree and would not be the same task.
"""

import argparse
import importlib
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import types

import numpy as np

MINATAR_GAMES = [
    ("Asterix", "asterix"),
    ("Breakout", "breakout"),
    ("Freeway", "freeway"),
    ("Seaquest", "seaquest"),
    ("SpaceInvaders", "space_invaders"),
]
MINATAR_STEPS = 20000
SPREAD_STEPS = 5000
SPREAD_AGENTS = 3
MASK64 = (1 << 64) - 1


def splitmix64(seed):
    """The generator of bench/env_speed_bench.cc (Steele, Lea & Flood 2014)."""
    x = seed
    while True:
        x = (x + 0x9E3779B97F4A7C15) & MASK64
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        yield z ^ (z >> 31)


def make_action_sequences():
    gen = splitmix64(2026)
    minatar = [next(gen) % 6 for _ in range(MINATAR_STEPS)]
    gen = splitmix64(2026)
    spread = [[next(gen) % 5 for _ in range(SPREAD_AGENTS)] for _ in range(SPREAD_STEPS)]
    return minatar, spread


# ------------------------------------------------------------------------------------------------
# Loading the originals


def bare_package(name, path):
    module = types.ModuleType(name)
    module.__path__ = [path]
    sys.modules[name] = module
    return module


def load_file(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def load_minatar(src):
    root = os.path.join(src, "minatar")
    if not os.path.isfile(os.path.join(root, "environment.py")):
        sys.exit(f"--minatar-src {src}: no minatar/environment.py there")
    bare_package("minatar", root)
    return importlib.import_module("minatar.environment").Environment


def install_gym_shim():
    if "gym" in sys.modules:
        return

    class Space:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs

    class Discrete(Space):
        def __init__(self, n):
            super().__init__(n)
            self.n = n

    class Box(Space):
        def __init__(self, low, high, shape=None, dtype=np.float32):
            super().__init__(low, high, shape, dtype)
            self.low, self.high, self.shape, self.dtype = low, high, shape, dtype

    class Tuple(Space):
        def __init__(self, spaces):
            super().__init__(spaces)
            self.spaces = spaces

    gym = types.ModuleType("gym")
    gym.Env = type("Env", (object,), {})
    spaces = types.ModuleType("gym.spaces")
    spaces.Space, spaces.Discrete, spaces.Box, spaces.Tuple = Space, Discrete, Box, Tuple
    envs = types.ModuleType("gym.envs")
    registration = types.ModuleType("gym.envs.registration")
    registration.EnvSpec = type("EnvSpec", (object,), {})
    gym.spaces, gym.envs, envs.registration = spaces, envs, registration
    sys.modules.update(
        {"gym": gym, "gym.spaces": spaces, "gym.envs": envs, "gym.envs.registration": registration}
    )


def load_mpe(src, core_src):
    mpe = os.path.join(src, "onpolicy", "envs", "mpe")
    if not os.path.isfile(os.path.join(mpe, "MPE_env.py")):
        sys.exit(f"--mpe-src {src}: no onpolicy/envs/mpe/MPE_env.py there")
    notes = []
    install_gym_shim()
    bare_package("onpolicy", os.path.join(src, "onpolicy"))
    bare_package("onpolicy.envs", os.path.join(src, "onpolicy", "envs"))
    bare_package("onpolicy.envs.mpe", mpe)
    if not os.path.isfile(os.path.join(mpe, "multi_discrete.py")):
        shim = types.ModuleType("onpolicy.envs.mpe.multi_discrete")
        shim.MultiDiscrete = type("MultiDiscrete", (object,), {})
        sys.modules[shim.__name__] = shim
        notes.append("multi_discrete.py absent: stand-in class (unused by Spread)")
    scenarios_dir = os.path.join(mpe, "scenarios")
    if not os.path.isfile(os.path.join(scenarios_dir, "__init__.py")):
        scenarios = bare_package("onpolicy.envs.mpe.scenarios", scenarios_dir)

        def load(name):
            stem = name[:-3] if name.endswith(".py") else name
            path = os.path.join(scenarios_dir, name)
            return load_file("onpolicy.envs.mpe.scenarios." + stem, path)

        scenarios.load = load
        notes.append("scenarios/__init__.py absent: load(name) imports scenarios/<name>")
    for part in ("core", "scenario"):
        own = os.path.join(mpe, part + ".py")
        if os.path.isfile(own):
            load_file("onpolicy.envs.mpe." + part, own)
            continue
        if core_src is None:
            sys.exit(f"--mpe-src has no onpolicy/envs/mpe/{part}.py: pass --mpe-core-src")
        other = os.path.join(core_src, "multiagent", part + ".py")
        if not os.path.isfile(other):
            sys.exit(f"--mpe-core-src {core_src}: no multiagent/{part}.py there")
        module = load_file("onpolicy.envs.mpe." + part, other)
        notes.append(f"{part}.py from {other}")
        if part == "core":
            patch_openai_core(module, notes)
        elif not hasattr(module.BaseScenario, "info"):
            module.BaseScenario.info = lambda self, agent, world: {}
            notes.append("BaseScenario.info added (returns {}: no 'fail' entry)")
    return importlib.import_module("onpolicy.envs.mpe.MPE_env").MPEEnv, notes


def patch_openai_core(core, notes):
    world_cls = core.World
    if not hasattr(world_cls, "assign_agent_colors"):

        def assign_agent_colors(self):
            for agent in self.agents:
                agent.color = (0.25, 0.25, 0.75)

        def assign_landmark_colors(self):
            for landmark in self.landmarks:
                landmark.color = np.array([0.25, 0.25, 0.25])

        world_cls.assign_agent_colors = assign_agent_colors
        world_cls.assign_landmark_colors = assign_landmark_colors
        notes.append("World.assign_agent_colors/assign_landmark_colors added (colours only)")
    if world_cls().damping != 0.25:
        old = world_cls().damping
        original_init = world_cls.__init__

        def init(self):
            original_init(self)
            self.damping = 0.25

        world_cls.__init__ = init
        notes.append(f"World.damping {old} -> 0.25 (openai's later core.py and MAPPO's value)")


# ------------------------------------------------------------------------------------------------
# The Python passes


def minatar_check(environment, game, actions, seed):
    env = environment(game)
    env.seed(seed)
    env.reset()
    episodes, total, obs_sum = 0, 0, 0
    for a in actions:
        r, terminal = env.act(a)
        total += int(r)
        obs_sum += int(env.state().sum())
        if terminal:
            episodes += 1
            env.reset()
    return {"steps": len(actions), "episodes": episodes, "return": total, "obs_sum": obs_sum}


def minatar_pass(env, actions, seed, copy_obs):
    """CPU seconds of one pass."""
    act, reset, state = env.act, env.reset, env.state
    buffer = np.empty(env.state_shape(), dtype=np.float32)
    start = time.process_time()
    env.seed(seed)
    reset()
    if copy_obs:
        for a in actions:
            _, terminal = act(a)
            buffer[...] = state()
            if terminal:
                reset()
    else:
        for a in actions:
            _, terminal = act(a)
            if terminal:
                reset()
    return time.process_time() - start


def spread_args():
    return argparse.Namespace(
        scenario_name="simple_spread", episode_length=25, num_agents=3, num_landmarks=3
    )


def one_hot(joint):
    eye = np.eye(5)
    return [np.stack([eye[a] for a in step]) for step in joint]


def spread_check(mpe_env, actions, seed):
    env = mpe_env(spread_args())
    env.seed(seed)
    env.reset()
    episodes, total, obs_sum = 0, 0.0, 0.0
    for onehot in actions:
        obs, rewards, dones, _ = env.step(onehot)
        total += float(rewards[0][0])
        obs_sum += sum(float(o.sum()) for o in obs)
        if np.all(dones):
            episodes += 1
            env.reset()
    return {"steps": len(actions), "episodes": episodes, "return": total, "obs_sum": obs_sum}


def spread_pass(env, actions, seed, copy_obs):
    step, reset = env.step, env.reset
    buffer = np.empty((env.n, env.observation_space[0].shape[0]), dtype=np.float32)
    start = time.process_time()
    env.seed(seed)
    reset()
    for onehot in actions:
        obs, _, dones, _ = step(onehot)
        if copy_obs:
            buffer[...] = obs
        if np.all(dones):
            reset()
    return time.process_time() - start


# ------------------------------------------------------------------------------------------------
# The C++ side


def run_cpp(binary, env, min_time):
    out = subprocess.run(
        [binary, "--benchmark_format=json", f"--benchmark_min_time={min_time}"],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    results = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("error_occurred"):
            sys.exit(f"{binary}: {b['name']}: {b.get('error_message')}")
        label = dict(kv.split("=") for kv in b.get("label", "").split())
        results[b["name"]] = (b["items_per_second"], {k: float(v) for k, v in label.items()})
    return results


def agree(python, cpp, exact):
    for key in ("steps", "episodes", "return", "obs_sum"):
        p, c = float(python[key]), cpp[key]
        if exact or key in ("steps", "episodes"):
            if p != c:
                return False
        elif abs(p - c) > 1e-9 * max(1.0, abs(p)):
            return False
    return True


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("binary", help="build dir's bench/env_speed_bench")
    parser.add_argument("--minatar-src", required=True)
    parser.add_argument("--mpe-src", required=True)
    parser.add_argument("--mpe-core-src", default=None)
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--min-time", type=float, default=0.3, help="C++ --benchmark_min_time")
    parser.add_argument("--min-ratio", type=float, default=50.0)
    args = parser.parse_args()
    if args.repetitions < 1:
        parser.error(f"--repetitions must be at least 1, got {args.repetitions}")
    if not 0 <= args.seed <= 0xFFFFFFFF:
        parser.error(f"--seed must be in [0, 4294967295], got {args.seed}")

    environment = load_minatar(args.minatar_src)
    mpe_env, notes = load_mpe(args.mpe_src, args.mpe_core_src)
    for note in notes:
        print("shim:", note)
    minatar_actions, spread_joint = make_action_sequences()
    spread_actions = one_hot(spread_joint)

    tmp = tempfile.mkdtemp(prefix="env_speed_")
    minatar_file = os.path.join(tmp, "minatar_actions.txt")
    spread_file = os.path.join(tmp, "spread_actions.txt")
    with open(minatar_file, "w") as f:
        f.writelines(f"{a}\n" for a in minatar_actions)
    with open(spread_file, "w") as f:
        f.writelines(",".join(map(str, step)) + "\n" for step in spread_joint)
    cpp_env = dict(os.environ)
    cpp_env.update(
        MNEMO_ENV_SPEED_MINATAR_ACTIONS=minatar_file,
        MNEMO_ENV_SPEED_SPREAD_ACTIONS=spread_file,
        MNEMO_ENV_SPEED_SEED=str(args.seed),
    )

    # (task, python env factory, pass function, actions)
    tasks = [(name, lambda g=game: environment(g), minatar_pass, minatar_actions)
             for name, game in MINATAR_GAMES]
    tasks.append(("simple_spread", lambda: mpe_env(spread_args()), spread_pass, spread_actions))
    # (table, task, Python mode: 0 step / 1 +obs, C++ benchmark)
    comparisons = []
    for name, _ in MINATAR_GAMES:
        comparisons += [("env", name, 0, f"BM_MinAtarStep/{name}"),
                        ("env", name, 1, f"BM_MinAtarStepObs/{name}"),
                        ("core", name, 0, f"BM_MinAtarGame/{name}"),
                        ("core", name, 1, f"BM_MinAtarGameObs/{name}")]
    comparisons += [("env", "simple_spread", 0, "BM_SpreadStep"),
                    ("env", "simple_spread", 1, "BM_SpreadStepObs")]

    checks = {name: minatar_check(environment, game, minatar_actions, args.seed)
              for name, game in MINATAR_GAMES}
    checks["simple_spread"] = spread_check(mpe_env, spread_actions, args.seed)

    py = {(t[0], mode): [] for t in tasks for mode in (0, 1)}
    cc = {c: [] for c in comparisons}
    ratios = {c: [] for c in comparisons}
    failed = False
    for rep in range(args.repetitions):
        rates = {}
        for name, make, run_pass, actions in tasks:
            env = make()
            for mode in (0, 1):
                rates[(name, mode)] = len(actions) / run_pass(env, actions, args.seed, mode)
                py[(name, mode)].append(rates[(name, mode)])
        cpp = run_cpp(args.binary, cpp_env, args.min_time)
        for c in comparisons:
            _, name, mode, bench = c
            cpp_rate, label = cpp[bench]
            if rep == 0 and not agree(checks[name], label, name != "simple_spread"):
                print(f"DISAGREE {name} ({bench}): python {checks[name]} C++ {label}")
                failed = True
            cc[c].append(cpp_rate)
            ratios[c].append(cpp_rate / rates[(name, mode)])
        print(f"repetition {rep + 1}/{args.repetitions} done", file=sys.stderr)

    def med(values):
        return f"{statistics.median(values):,.0f}"

    def ratio_cell(c):
        return f"{statistics.median(ratios[c]):.1f}x ({min(ratios[c]):.1f}-{max(ratios[c]):.1f})"

    print(f"\nCPU: {cpu_model()}; one thread; CPU time; median of {args.repetitions} repetitions "
          "(ratio: median, and its range over the repetitions)")
    print(f"agreement (untimed pass on a fresh env, the same actions, seed {args.seed}):")
    for name, c in checks.items():
        print(f"  {name}: steps {c['steps']}, episodes {c['episodes']}, return "
              f"{c['return']:.10g}, obs_sum {c['obs_sum']:.10g}")
    by_key = {c[:3]: c for c in comparisons}  # (table, task, mode) -> comparison
    print("\nThe env API: Python act()/step() vs C++ Env::Step (which always builds the "
          "observation); +obs: the observation also copied into a float32 array")
    print("| task | Python steps/s | C++ steps/s | ratio | Python +obs | C++ +obs | ratio |")
    print("|---|---|---|---|---|---|---|")
    low = False
    for name, *_ in tasks:
        cells = []
        for mode in (0, 1):
            c = by_key[("env", name, mode)]
            low = low or statistics.median(ratios[c]) < args.min_ratio
            cells += [med(py[(name, mode)]), med(cc[c]), ratio_cell(c)]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("\nDiagnostic, MinAtar: the C++ game core (the sticky draw and Game::Act, no validation, "
          "no observation) vs act(); +obs: the core plus Game::ObserveInto copied as float32 vs "
          "act() + state()")
    print("| game | C++ core steps/s | ratio to act() | C++ core +obs | ratio to act()+state() |")
    print("|---|---|---|---|---|")
    for name, _ in MINATAR_GAMES:
        step, obs = by_key[("core", name, 0)], by_key[("core", name, 1)]
        print(f"| {name} | {med(cc[step])} | {ratio_cell(step)} | {med(cc[obs])} | "
              f"{ratio_cell(obs)} |")
    if failed:
        print("FAIL: the two sides disagree (see DISAGREE above)")
        return 1
    if low:
        print(f"BELOW TARGET: a median env-API ratio is under {args.min_ratio:g}x")
        return 2
    print(f"OK: both sides agree and every median env-API ratio is at least {args.min_ratio:g}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
