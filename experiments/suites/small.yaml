# small: issue 14's task list at budgets that fit about 90 minutes of a 2-core machine with
# `mnemo experiment run experiments/suites/small.yaml --out results/small/runs --jobs 2`
# (it survives being stopped: run the same command again and it resumes).
#
# The budgets are a small fraction of the paper's (1M-2M steps): these numbers say what happens
# early in training, not at convergence, and the report must not compare them with the paper's.
#
# How the budgets were chosen: CPU seconds of short runs of this binary (Release -O2, one thread,
# `/usr/bin/time` user time of `mnemo train ... --quiet`, 2026-12-21; the machine was shared, so
# wall times were useless but CPU times hold; they agree with the README's quiet-machine
# benchmarks, e.g. one 256-256 TD3 update 2.9 ms):
#   TD3 update, 400-300 nets (Hopper, HalfCheetah presets)   6.1 ms   (DDPG 5.2 ms; + Mnemo-G 5%)
#   TD3 update, 400-300, LunarLanderCont. / BipedalWalker    6.5 / 6.9 ms
#   TD3 update, 256-256 (CleanRL default: InvPendulum,       3.3 ms   (DDPG ~2.8 ms)
#     InvDoublePendulum, Reacher)
#   TD3 / DDPG Pendulum preset (64-64, batch 100), per step  0.14 / 0.09 ms (+ Mnemo-G ~45%)
#   PPO per env step: Hopper 0.10 ms, BipedalWalker 0.083 ms, LunarLander 0.032 ms,
#     MinAtar Breakout 0.10 ms, Seaquest 0.15 ms (the presets' networks)
# Off-policy cells: 15,000 steps with learning_starts 1,000 = 14,000 updates:
#   256-256 tasks: (14,000 × (3.3 + 2.8) ms) × 3 seeds × 2 arms × 1.025 ≈ 525 s per task, × 3 = 1,575 s
#   Hopper, HalfCheetah: (14,000 × (6.1 + 5.2) ms) × 6 × 1.025 ≈ 975 s per task,  × 2 = 1,950 s
#   LunarLanderContinuous, BipedalWalker: 14,000 × (12 | 12.8) ms × 6 × 1.025 ≈ 1,035 + 1,100 s
#   Pendulum, 20,000 steps (the presets' budget; they learn it): (2.8 + 1.8 s) × 6 × 1.2 ≈ 35 s
#   sum ≈ 5,700 CPU s
# PPO cells (196,608 steps = 96 × 2048, a multiple of every preset's batch; BipedalWalker's batch
# is 32 × 2048: 4 iterations; Pendulum its preset's 307,200): ≈ 125 s per seed-arm over the 8
# continuous tasks, × 6 × 1.1 (Mnemo-π) ≈ 820 s; CartPole + LunarLander ≈ 50 s; the five
# MinAtar games at 196,608 steps ≈ 25 s per cell × 30 × 1.1 ≈ 825 s.
# MAPPO on simple_spread, 201,600 steps = 63 iterations of 128 × 25 (≈ 0.5 CPU s per iteration,
# README): ≈ 32 s per seed-arm × 6 × 1.2 (Mnemo-π) ≈ 230 s.
# Total ≈ 7,600 CPU s ≈ 64 min with two jobs; the rest of the 90 minutes is the margin for
# slower cores.
name: small
seeds: [123, 321, 666]
protocol:
  eval_every: 1500
  eval_episodes: 5
  checkpoint_every: 5000
resources: {cpus: 1, mem: 2G, time: "00:30:00"}
entries:
  # DDPG and TD3 (Mnemo-G), Pendulum at its presets' budget.
  - algo: ddpg
    envs: [Pendulum-v1]
    steps: 20000
    protocol: {eval_every: 2000}
  - algo: td3
    envs: [Pendulum-v1]
    steps: 20000
    protocol: {eval_every: 2000}
  - algo: ddpg
    envs: [InvertedPendulum-v4, InvertedDoublePendulum-v4, Reacher-v4, Hopper-v4, HalfCheetah-v4,
           LunarLanderContinuous-v2, BipedalWalker-v3]
    steps: 15000
    set: {ddpg.learning_starts: 1000}
  - algo: td3
    envs: [InvertedPendulum-v4, InvertedDoublePendulum-v4, Reacher-v4, Hopper-v4, HalfCheetah-v4,
           LunarLanderContinuous-v2, BipedalWalker-v3]
    steps: 15000
    set: {td3.learning_starts: 1000}
  # PPO (Mnemo-π), continuous.
  - algo: ppo
    envs: [Pendulum-v1]
    steps: 307200
    protocol: {eval_every: 20480, checkpoint_every: 102400}
  - algo: ppo
    envs: [InvertedPendulum-v4, InvertedDoublePendulum-v4, Reacher-v4, Hopper-v4, HalfCheetah-v4,
           LunarLanderContinuous-v2]
    steps: 196608
    protocol: {eval_every: 16384, checkpoint_every: 65536}
  - algo: ppo
    envs: [BipedalWalker-v3]
    steps: 262144
    protocol: {eval_every: 65536, checkpoint_every: 65536}
  # PPO (Mnemo-π), discrete.
  - algo: ppo
    envs: [CartPole-v1]
    steps: 98304
    protocol: {eval_every: 8192, checkpoint_every: 32768}
  - algo: ppo
    envs: [LunarLander-v2]
    steps: 196608
    protocol: {eval_every: 16384, checkpoint_every: 65536}
  - algo: ppo
    envs: [MinAtar/Asterix-v1, MinAtar/Breakout-v1, MinAtar/Freeway-v1, MinAtar/Seaquest-v1,
           MinAtar/SpaceInvaders-v1]
    steps: 196608
    protocol: {eval_every: 16384, checkpoint_every: 65536}
  # MAPPO (Mnemo-π) on the particle world: the preset's 128 copies × 25 steps, 63 iterations.
  - algo: mappo
    envs: [mpe/simple_spread]
    steps: 201600
    protocol: {eval_every: 40000, eval_episodes: 10, checkpoint_every: 80000}
