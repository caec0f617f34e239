# Tuned DDPG settings per task, RL-Zoo style (see td3.yaml for the format). Values not given stay
# at the base (ddpg.preset, default cleanrl: CleanRL ddpg_continuous_action.py,
# vwxyzjn/cleanrl@fe8d8a03, whose actor is delayed: policy_frequency 2).
#
# Zoo entries: SB3's DDPG is its TD3 with policy_delay 1 and no target smoothing, so they set
# ddpg.policy_frequency 1; SB3 has one learning rate, given to both optimisers; SB3's batch 256.
# The zoo's Box2D entries train once per episode (train_freq [1, "episode"], gradient_steps -1:
# as many updates as the episode had steps); this loop updates once per step, the same count.

Pendulum-v1:
  provenance: >-
    The settings tests/agents/ddpg_slow_test.cc shows learning in 20k steps (seeds 0-2): CleanRL
    defaults with RLtools' Pendulum sizes (64-64, Adam lr 1e-3 eps 1e-7, batch 100, replay 10,000,
    100 warm-up steps; rl-tools@9acdf5c, shared/anchors/rl-benchmarks.md §4c) at the zoo's
    20,000-step budget. Not the zoo's ddpg.yml Pendulum entry (rl-baselines3-zoo@1159e284:
    gamma 0.98, [400, 300], buffer 200k, 10k random steps), untested here.
  train:
    total_steps: 20000
    eval_every: 2000
    eval_episodes: 10
    checkpoint_every: 10000
  ddpg:
    actor_hidden: [64, 64]
    critic_hidden: [64, 64]
    actor_optimizer: {learning_rate: 0.001, eps: 1.0e-7}
    critic_optimizer: {learning_rate: 0.001, eps: 1.0e-7}
    batch_size: 100
    buffer_size: 10000
    learning_starts: 100

MountainCarContinuous-v0:
  provenance: >-
    CleanRL defaults: the zoo's entry uses Ornstein-Uhlenbeck noise (sigma 0.5), which agents/
    does not implement; the zoo's 300k-step budget is kept.
  train:
    total_steps: 300000

LunarLanderContinuous-v2:
  provenance: >-
    RL Zoo ddpg.yml LunarLanderContinuous-v2 (DLR-RM/rl-baselines3-zoo@1159e284): 300k steps,
    gamma 0.98, buffer 200k, learning_starts 10k, normal noise 0.1, lr 1e-3, [400, 300].
  train:
    total_steps: 300000
  ddpg: &zoo_box2d
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.98
    buffer_size: 200000
    learning_starts: 10000
    exploration_noise: 0.1
    exploration_noise_final: 0.1
    policy_frequency: 1
    batch_size: 256

BipedalWalker-v3:
  provenance: >-
    RL Zoo ddpg.yml BipedalWalker-v3 (DLR-RM/rl-baselines3-zoo@1159e284): 1M steps, otherwise as
    its LunarLanderContinuous entry.
  train:
    total_steps: 1000000
  ddpg: *zoo_box2d

InvertedPendulum-v4:
  provenance: >-
    CleanRL defaults (no tuned value in the anchors; CleanRL reports 642.68 +- 69.56 with them,
    docs/rl-algorithms/ddpg.md), 1M steps.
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
    RL Zoo MuJoCo v4 settings, which its DDPG shares with its TD3 (rl-baselines3-zoo@22e3ff24,
    shared/anchors/rl-benchmarks.md §2c): 1M steps, learning_starts 10k, normal noise 0.1, lr 1e-3,
    batch 256, [400, 300], gamma 0.99; SB3 DDPG's actor every update.
  train:
    total_steps: 1000000
  ddpg: &zoo_mujoco
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.99
    learning_starts: 10000
    exploration_noise: 0.1
    exploration_noise_final: 0.1
    policy_frequency: 1
    batch_size: 256

Walker2d-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  ddpg: *zoo_mujoco

HalfCheetah-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  ddpg: *zoo_mujoco

Ant-v4:
  provenance: *zoo_mujoco_text
  train:
    total_steps: 1000000
  ddpg: *zoo_mujoco

Swimmer-v4:
  provenance: RL Zoo MuJoCo v4 settings with Swimmer's gamma 0.9999.
  train:
    total_steps: 1000000
  ddpg:
    actor_hidden: [400, 300]
    critic_hidden: [400, 300]
    actor_optimizer: {learning_rate: 0.001}
    critic_optimizer: {learning_rate: 0.001}
    gamma: 0.9999
    learning_starts: 10000
    exploration_noise: 0.1
    exploration_noise_final: 0.1
    policy_frequency: 1
    batch_size: 256

Humanoid-v4:
  provenance: RL Zoo MuJoCo v4 settings with Humanoid's 2M steps.
  train:
    total_steps: 2000000
  ddpg: *zoo_mujoco
