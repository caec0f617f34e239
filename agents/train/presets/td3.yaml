# Tuned TD3 settings per task, RL-Zoo style: one entry per task id (applied by `mnemo train` by
# default, before --config and --set), plus named presets (`--preset NAME`). Keys are the config
# keys of agents/train/config.h; every entry says where its values come from. Values not given
# stay at the base (td3.preset, default cleanrl: CleanRL td3_continuous_action.py,
# vwxyzjn/cleanrl@fe8d8a03).
#
# RL Zoo values are from DLR-RM/rl-baselines3-zoo@22e3ff24 hyperparams/td3.yml as summarised in
# shared/anchors/rl-benchmarks.md §2c. SB3 defaults fill what the zoo leaves out (SB3@e05d2dbe:
# batch 256, τ 0.005, train_freq 1, gradient_steps 1, policy_delay 2, target noise 0.2 / 0.5).
# SB3 has one learning rate for actor and critics, so both optimisers get it.

Pendulum-v1:
  provenance: >-
    RLtools' standalone Pendulum TD3 (rl-tools@9acdf5c, src/rl/environments/pendulum/td3/cpu/
    standalone.cpp; TD3Options::RLtoolsPendulum(): 64-64 ReLU, Adam lr 1e-3 eps 1e-7, batch 100,
    replay 10,000, 100 warm-up steps) at the zoo's 20,000-step budget; these are the settings
    tests/agents/td3_slow_test.cc shows learning in 20k steps (seeds 0-2). Not the zoo's td3.yml
    Pendulum-v1 entry (gamma 0.98, [400, 300], buffer 200k, 10k random steps): its warm-up is half
    of the budget and it is untested here. Evaluation every 2,000 steps, 10 episodes.
  td3:
    preset: rltools_pendulum
  train:
    total_steps: 20000
    eval_every: 2000
    eval_episodes: 10
    checkpoint_every: 10000

rltools-pendulum:
  provenance: >-
    RLtools' standalone Pendulum TD3 as measured in shared/anchors/rl-benchmarks.md §4c
    (rl-tools@9acdf5c): TD3Options::RLtoolsPendulum() with its loop, 20,000 env steps, replay
    10,000, 100 warm-up steps, batch 100, 10 deterministic evaluation episodes at the end only.
  train:
    env_id: Pendulum-v1
    total_steps: 20000
    eval_every: 0
    eval_episodes: 10
    checkpoint_every: 0
  td3:
    preset: rltools_pendulum

MountainCarContinuous-v0:
  provenance: >-
    CleanRL defaults: the zoo's entry uses Ornstein-Uhlenbeck noise (sigma 0.5), which agents/
    does not implement (Gaussian exploration only); the zoo's 300k-step budget is kept.
  train:
    total_steps: 300000

LunarLanderContinuous-v2:
  provenance: >-
    RL Zoo td3.yml LunarLanderContinuous-v3 (the same settings as its Pendulum entry at 300k
    steps; this project registers the Gymnasium v2 id): gamma 0.98, buffer 200k, learning_starts
    10k, normal noise 0.1, lr 1e-3, [400, 300]; SB3's batch 256.
  train:
    total_steps: 300000
  td3: &zoo_box2d
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.98
    buffer_size: 200000
    learning_starts: 10000
    exploration_noise: 0.1
    batch_size: 256

BipedalWalker-v3:
  provenance: >-
    RL Zoo td3.yml BipedalWalker-v3: 1M steps, otherwise its Pendulum settings (gamma 0.98,
    buffer 200k, learning_starts 10k, normal noise 0.1, lr 1e-3, [400, 300]); SB3's batch 256.
  train:
    total_steps: 1000000
  td3: *zoo_box2d

InvertedPendulum-v4:
  provenance: >-
    CleanRL defaults (no tuned value in the anchors; CleanRL reports 968.99 +- 25.80 with them,
    docs/rl-algorithms/td3.md) with the zoo's MuJoCo budget of 1M steps.
  train:
    total_steps: 1000000

InvertedDoublePendulum-v4:
  provenance: CleanRL defaults (no tuned value in the anchors), 1M steps.
  train:
    total_steps: 1000000

Reacher-v4:
  provenance: CleanRL defaults (no tuned value in the anchors), 1M steps.
  train:
    total_steps: 1000000

Hopper-v4:
  provenance: &zoo_mujoco_text >-
    RL Zoo td3.yml MuJoCo v4: 1M steps, learning_starts 10k, normal noise 0.1, lr 1e-3, batch 256,
    [400, 300], gamma 0.99.
  train:
    total_steps: 1000000
  td3: &zoo_mujoco
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.99
    learning_starts: 10000
    exploration_noise: 0.1
    batch_size: 256

Walker2d-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  td3: *zoo_mujoco

HalfCheetah-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  td3: *zoo_mujoco

Ant-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  td3: *zoo_mujoco

Swimmer-v4:
  provenance: RL Zoo td3.yml MuJoCo v4 settings with Swimmer's gamma 0.9999.
  train:
    total_steps: 1000000
  td3:
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.9999
    learning_starts: 10000
    exploration_noise: 0.1
    batch_size: 256

Humanoid-v4:
  provenance: RL Zoo td3.yml MuJoCo v4 settings with Humanoid's 2M steps.
  train:
    total_steps: 2000000
  td3: *zoo_mujoco
