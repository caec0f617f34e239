# paper: the protocol of the Mnemo paper's Tables 1-2 (/work/shared/paper/mnemo.md), for a cluster.
# Planned, not run here: `mnemo experiment plan experiments/suites/paper.yaml --out DIR
# --emit slurm` writes the job array: (5 + 5 + 9) tasks × 3 seeds × 2 arms = 114 cells.
#
# Budgets. Table 2 states them: MuJoCo/Box2D 2M steps, Atari 30M frames. Table 1 (DDPG/TD3) states
# none; the appendix paragraph on hardware and wall-clock time says a MuJoCo run such as Ant takes 2M steps "with
# DDPG/TD3 or PPO", so 2M is used for every Table 1 task too (an assumption, said so in the
# paper block's budget field). Env versions are not stated either: the Gymnasium v4 MuJoCo ids
# (the ids the presets of agents/train/presets/ use) and BipedalWalker-v3. The Atari rows have no
# task here (the ALE is not registered; the MinAtar games are a different benchmark), so they
# appear in the paper block only, for the report's side-by-side table.
#
# Resources: TD3/DDPG 2M steps at ~300 env steps/s (one 256-256 TD3 update ~2.9 ms on one core,
# README "Agents") is ~2 h; Humanoid's larger observation a little more; PPO 2M steps at ~10^4
# steps/s well under an hour. The times below leave a factor ~3 for slower cluster cores; a task
# that runs out requeues itself and resumes (plan.h).
name: paper
seeds: [123, 321, 666]
protocol:
  eval_every: 5000
  eval_episodes: 10
  checkpoint_every: 50000
resources: {cpus: 1, mem: 4G, time: "08:00:00"}
entries:
  # Table 1, DDPG.
  - algo: ddpg
    envs: [Hopper-v4, HumanoidStandup-v4, Ant-v4, Walker2d-v4, BipedalWalker-v3]
    steps: 2000000
  # Table 1, TD3.
  - algo: td3
    envs: [Hopper-v4, Humanoid-v4, Ant-v4, HalfCheetah-v4, BipedalWalker-v3]
    steps: 2000000
    resources: {time: "12:00:00"}
  # Table 2, PPO (MuJoCo and Box2D, 2M steps).
  - algo: ppo
    envs: [Walker2d-v4, Reacher-v4, Swimmer-v4, HalfCheetah-v4, HumanoidStandup-v4, Humanoid-v4,
           Ant-v4, Hopper-v4, BipedalWalker-v3]
    steps: 2000000
    resources: {time: "04:00:00"}
paper:
  source: "Mnemo paper, Table 1 (DDPG/TD3; budget not stated) and Table 2 (PPO; MuJoCo/Box2D 2M steps, Atari 30M frames); mean ± std over runs"
  results:
    # Table 1, DDPG | DDPG + Mnemo.
    - {algo: ddpg, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: false, mean: 1089.81, std: 261.51, budget: "not stated"}
    - {algo: ddpg, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: true, mean: 1143.87, std: 639.81, budget: "not stated"}
    - {algo: ddpg, env: HumanoidStandup-v4, label: "MuJoCo - HumanoidStandup", mnemo: false, mean: 10128.78, std: 1508.89, budget: "not stated"}
    - {algo: ddpg, env: HumanoidStandup-v4, label: "MuJoCo - HumanoidStandup", mnemo: true, mean: 10308.15, std: 1344.99, budget: "not stated"}
    - {algo: ddpg, env: Ant-v4, label: "MuJoCo - Ant", mnemo: false, mean: 2.06, std: 146.52, budget: "not stated"}
    - {algo: ddpg, env: Ant-v4, label: "MuJoCo - Ant", mnemo: true, mean: 197.08, std: 277.99, budget: "not stated"}
    - {algo: ddpg, env: Walker2d-v4, label: "MuJoCo - Walker2d", mnemo: false, mean: 1331.47, std: 1460.30, budget: "not stated"}
    - {algo: ddpg, env: Walker2d-v4, label: "MuJoCo - Walker2d", mnemo: true, mean: 1654.58, std: 1657.74, budget: "not stated"}
    - {algo: ddpg, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: false, mean: -92.64, std: 12.42, budget: "not stated"}
    - {algo: ddpg, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: true, mean: -37.61, std: 275.35, budget: "not stated"}
    # Table 1, TD3 | TD3 + Mnemo.
    - {algo: td3, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: false, mean: 3007.61, std: 682.26, budget: "not stated"}
    - {algo: td3, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: true, mean: 3089.00, std: 748.61, budget: "not stated"}
    - {algo: td3, env: Humanoid-v4, label: "MuJoCo - Humanoid", mnemo: false, mean: 289.02, std: 3.67, budget: "not stated"}
    - {algo: td3, env: Humanoid-v4, label: "MuJoCo - Humanoid", mnemo: true, mean: 322.34, std: 2.48, budget: "not stated"}
    - {algo: td3, env: Ant-v4, label: "MuJoCo - Ant", mnemo: false, mean: 2595.91, std: 1159.40, budget: "not stated"}
    - {algo: td3, env: Ant-v4, label: "MuJoCo - Ant", mnemo: true, mean: 4194.72, std: 1568.33, budget: "not stated"}
    - {algo: td3, env: HalfCheetah-v4, label: "MuJoCo - HalfCheetah", mnemo: false, mean: 8813.85, std: 393.89, budget: "not stated"}
    - {algo: td3, env: HalfCheetah-v4, label: "MuJoCo - HalfCheetah", mnemo: true, mean: 10367.48, std: 331.46, budget: "not stated"}
    - {algo: td3, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: false, mean: 225.21, std: 37.82, budget: "not stated"}
    - {algo: td3, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: true, mean: 282.64, std: 71.73, budget: "not stated"}
    # Table 2, PPO | PPO + Mnemo, MuJoCo (2M steps).
    - {algo: ppo, env: Walker2d-v4, label: "Mujoco - Walker2d", mnemo: false, mean: 3209.14, std: 1374.56, budget: "2M steps"}
    - {algo: ppo, env: Walker2d-v4, label: "Mujoco - Walker2d", mnemo: true, mean: 4586.33, std: 2110.27, budget: "2M steps"}
    - {algo: ppo, env: Reacher-v4, label: "Mujoco - Reacher", mnemo: false, mean: -5.52, std: 0.58, budget: "2M steps"}
    - {algo: ppo, env: Reacher-v4, label: "Mujoco - Reacher", mnemo: true, mean: -5.26, std: 1.53, budget: "2M steps"}
    - {algo: ppo, env: Swimmer-v4, label: "Mujoco - Swimmer", mnemo: false, mean: 92.29, std: 0.87, budget: "2M steps"}
    - {algo: ppo, env: Swimmer-v4, label: "Mujoco - Swimmer", mnemo: true, mean: 111.10, std: 5.88, budget: "2M steps"}
    - {algo: ppo, env: HalfCheetah-v4, label: "Mujoco - HalfCheetah", mnemo: false, mean: 5052.39, std: 1999.43, budget: "2M steps"}
    - {algo: ppo, env: HalfCheetah-v4, label: "Mujoco - HalfCheetah", mnemo: true, mean: 6659.97, std: 1316.39, budget: "2M steps"}
    - {algo: ppo, env: HumanoidStandup-v4, label: "Mujoco - HumanoidStandup", mnemo: false, mean: 58355.59, std: 2351.22, budget: "2M steps"}
    - {algo: ppo, env: HumanoidStandup-v4, label: "Mujoco - HumanoidStandup", mnemo: true, mean: 117143.71, std: 48593.62, budget: "2M steps"}
    - {algo: ppo, env: Humanoid-v4, label: "Mujoco - Humanoid", mnemo: false, mean: 311.98, std: 28.98, budget: "2M steps"}
    - {algo: ppo, env: Humanoid-v4, label: "Mujoco - Humanoid", mnemo: true, mean: 444.68, std: 62.63, budget: "2M steps"}
    - {algo: ppo, env: Ant-v4, label: "Mujoco - Ant", mnemo: false, mean: 2250.26, std: 270.81, budget: "2M steps"}
    - {algo: ppo, env: Ant-v4, label: "Mujoco - Ant", mnemo: true, mean: 2667.34, std: 297.72, budget: "2M steps"}
    - {algo: ppo, env: Hopper-v4, label: "Mujoco - Hopper", mnemo: false, mean: 1851.90, std: 1522.27, budget: "2M steps"}
    - {algo: ppo, env: Hopper-v4, label: "Mujoco - Hopper", mnemo: true, mean: 2378.05, std: 862.16, budget: "2M steps"}
    # Table 2, Box2D (2M steps).
    - {algo: ppo, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: false, mean: 95.27, std: 78.52, budget: "2M steps"}
    - {algo: ppo, env: BipedalWalker-v3, label: "Box2D - BipedalWalker", mnemo: true, mean: 264.86, std: 36.13, budget: "2M steps"}
    # Table 2, Atari (30M frames; no such task here: the paper's numbers only).
    - {algo: ppo, env: ALE/AirRaid-v5, label: "Atari - Air Raid", mnemo: false, mean: 7147.20975, std: 2829.97, budget: "30M frames"}
    - {algo: ppo, env: ALE/AirRaid-v5, label: "Atari - Air Raid", mnemo: true, mean: 7818.44865, std: 4187.28, budget: "30M frames"}
    - {algo: ppo, env: ALE/Alien-v5, label: "Atari - Alien", mnemo: false, mean: 1468.51, std: 278.25, budget: "30M frames"}
    - {algo: ppo, env: ALE/Alien-v5, label: "Atari - Alien", mnemo: true, mean: 2256.74, std: 672.02, budget: "30M frames"}
    - {algo: ppo, env: ALE/Amidar-v5, label: "Atari - Amidar", mnemo: false, mean: 1135.31636, std: 192.64, budget: "30M frames"}
    - {algo: ppo, env: ALE/Amidar-v5, label: "Atari - Amidar", mnemo: true, mean: 1382.9635, std: 584.51, budget: "30M frames"}
    - {algo: ppo, env: ALE/Assault-v5, label: "Atari - Assault", mnemo: false, mean: 8761.00, std: 2956.74, budget: "30M frames"}
    - {algo: ppo, env: ALE/Assault-v5, label: "Atari - Assault", mnemo: true, mean: 9773.18, std: 2737.39, budget: "30M frames"}
    - {algo: ppo, env: ALE/Asterix-v5, label: "Atari - Asterix", mnemo: false, mean: 4794.55998, std: 1820.52, budget: "30M frames"}
    - {algo: ppo, env: ALE/Asterix-v5, label: "Atari - Asterix", mnemo: true, mean: 5156.96704, std: 2033.43, budget: "30M frames"}
    - {algo: ppo, env: ALE/Breakout-v5, label: "Atari - Breakout", mnemo: false, mean: 291.36, std: 105.37, budget: "30M frames"}
    - {algo: ppo, env: ALE/Breakout-v5, label: "Atari - Breakout", mnemo: true, mean: 314.32, std: 94.85, budget: "30M frames"}
    - {algo: ppo, env: ALE/SpaceInvaders-v5, label: "Atari - Space Invader", mnemo: false, mean: 908.11, std: 153.75, budget: "30M frames"}
    - {algo: ppo, env: ALE/SpaceInvaders-v5, label: "Atari - Space Invader", mnemo: true, mean: 1273.56, std: 496.69, budget: "30M frames"}
    - {algo: ppo, env: ALE/StarGunner-v5, label: "Atari - Star Gunner", mnemo: false, mean: 46474.40, std: 15348.79, budget: "30M frames"}
    - {algo: ppo, env: ALE/StarGunner-v5, label: "Atari - Star Gunner", mnemo: true, mean: 52526.61, std: 11053.73, budget: "30M frames"}
