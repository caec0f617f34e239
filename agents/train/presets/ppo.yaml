# Tuned PPO settings per task, RL-Zoo style: one entry per task id (applied by `mnemo train` by
# default, before --config and --set), plus named presets (`--preset NAME`). Keys are the config
# keys of agents/train/config.h and agents/train/ppo_config_keys.h; every entry says where its
# values come from. Values not given stay at the base (ppo.preset, default cleanrl: CleanRL
# ppo_continuous_action.py, vwxyzjn/cleanrl@fe8d8a03; cleanrl_discrete: CleanRL ppo.py).
# Observation and reward normalisation (train.normalize_observation / normalize_reward) are
# "auto" unless an entry says otherwise: on for Box actions, off for discrete ones, as CleanRL's
# two scripts. RL Zoo values are from DLR-RM/rl-baselines3-zoo hyperparams/ppo.yml as summarised
# in shared/anchors/rl-benchmarks.md §2c; SB3 defaults fill what the zoo leaves out (batch 64,
# vf_coef 0.5, max_grad_norm 0.5, no value clipping, constant lr, Adam eps 1e-5, log-std 0).

CartPole-v1:
  provenance: >-
    CleanRL ppo.py's Args (PPOOptions::CleanRLDiscrete(): 4 envs x 128 steps, 4 minibatches, 4
    epochs, lr 2.5e-4 annealed, clip 0.2, clip_vloss, vf 0.5, ent 0.01, grad clip 0.5, 64-64 tanh,
    500k steps); no normalisation (ppo.py has none). Evaluation every 10,240 steps (20
    iterations), 10 episodes.
  ppo:
    preset: cleanrl_discrete
  train:
    total_steps: 500000
    eval_every: 10240
    eval_episodes: 10
    checkpoint_every: 102400

Pendulum-v1:
  provenance: >-
    RLtools' Pendulum PPO (rl-tools@9acdf5c, src/rl/environments/pendulum/ppo/cpu/;
    PPOOptions::RLtoolsPendulum(): 4 envs x 1024 steps, minibatch 256, 2 epochs, lr 1e-3
    constant, Adam eps 1e-8, no grad clip, 64-64 ReLU, initial std 2, gamma 0.9, lambda 0.95),
    307,200 steps, no normalisation (RLtools': effectively off), evaluated every 20,480 steps with
    10 episodes. Not the zoo's ppo.yml entry (4 envs x 1024, 100k steps, gamma 0.9, 10 epochs, lr
    1e-3, VecNormalize, gSDE with sde_sample_freq 4): gSDE is not implemented here.
  ppo:
    preset: rltools_pendulum
  train:
    total_steps: 307200
    eval_every: 20480
    eval_episodes: 10
    checkpoint_every: 102400
    normalize_observation: false
    normalize_reward: false

InvertedPendulum-v4:
  provenance: >-
    CleanRL ppo_continuous_action.py's Args (1 env x 2048 steps, 32 minibatches, 10 epochs, lr
    3e-4 annealed, clip 0.2, clip_vloss, vf 0.5, ent 0, grad clip 0.5, 64-64 tanh, observation and
    reward normalisation with clip 10) at the issue's 150k-step budget (CleanRL's benchmark runs
    1M); evaluation every 10,240 steps, 10 episodes.
  train:
    total_steps: 153600
    eval_every: 10240
    eval_episodes: 10
    checkpoint_every: 51200

HalfCheetah-v4:
  provenance: >-
    CleanRL ppo_continuous_action.py's Args and its 1M-step MuJoCo v4 benchmark
    (docs/rl-algorithms/ppo.md, shared/anchors/rl-benchmarks.md §1); evaluation every 20,480
    steps, 10 episodes.
  train:
    total_steps: 1000000
    eval_every: 20480
    eval_episodes: 10
    checkpoint_every: 204800

Hopper-v4:
  provenance: >-
    CleanRL ppo_continuous_action.py's Args and its 1M-step MuJoCo v4 benchmark
    (docs/rl-algorithms/ppo.md, shared/anchors/rl-benchmarks.md §1); evaluation every 20,480
    steps, 10 episodes.
  train:
    total_steps: 1000000
    eval_every: 20480
    eval_episodes: 10
    checkpoint_every: 204800

BipedalWalker-v3:
  provenance: >-
    RL Zoo ppo.yml BipedalWalker-v3 (shared/anchors/rl-benchmarks.md §2c): VecNormalize (here the
    loop's observation and reward normalisation), 32 envs x 2048 steps, batch 64 (1024
    minibatches), gamma 0.999, lambda 0.95, 10 epochs, lr 3e-4, clip 0.18, ent 0, 5M steps; SB3
    defaults for the rest (vf 0.5, grad clip 0.5, no value clipping, constant lr, Adam eps 1e-5,
    64-64 tanh, initial std 1). Evaluation every 131,072 steps (2 iterations), 10 episodes.
  ppo:
    num_envs: 32
    num_steps: 2048
    num_minibatches: 1024
    update_epochs: 10
    gamma: 0.999
    gae_lambda: 0.95
    clip_coef: 0.18
    clip_vloss: false
    ent_coef: 0.0
    anneal_lr: false
  train:
    total_steps: 5000000
    eval_every: 131072
    eval_episodes: 10
    checkpoint_every: 655360

rltools-pendulum:
  provenance: >-
    RLtools' Pendulum PPO as measured in shared/anchors/rl-benchmarks.md §4c (rl-tools@9acdf5c,
    src/rl/environments/pendulum/ppo/cpu/training.cpp): PPOOptions::RLtoolsPendulum() (4 envs x
    1024 steps, 75 iterations = 307,200 steps, minibatch 256, 2 epochs, Adam lr 1e-3 constant eps
    1e-8, no grad clip, 64-64 ReLU, initial std 2.0, gamma 0.9, lambda 0.95, clip 0.2, no value
    clipping, ent 0, 0.5 MSE value loss, per-minibatch advantage normalisation), observation
    normalisation off (RLtools': effectively off) and no reward normalisation, 1000 deterministic
    evaluation episodes at the end only. Deviation: truncation is bootstrapped here (RLtools sets
    the TD error at a truncation to 0).
  train:
    env_id: Pendulum-v1
    total_steps: 307200
    eval_every: 0
    eval_episodes: 1000
    checkpoint_every: 0
    normalize_observation: false
    normalize_reward: false
  ppo:
    preset: rltools_pendulum

# MinAtar (envs/minatar/, docs/minatar.md): one entry per game and version, all the same settings.
# gymnax-blines' MinAtar PPO with the MinAtar paper's conv torso (PPOOptions::GymnaxMinAtar(),
# shared/specs/minatar.md §8.1 and §8.3). Observation and reward normalisation are off: the
# observation is a 0/1 grid (and blines normalises neither).

MinAtar/Asterix-v1:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Asterix-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 15 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; minimal action set. Deviations: the MinAtar paper's torso
    (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128 ReLU units; blines uses a 2x256 MLP),
    8 envs instead of 64 (one core; minibatch 128, an update every 1,024 steps), constant lr without
    blines' 5% warm-up, CleanRL's value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky
    actions (p 0.1) and has no 1000-step episode cap, which gymnax does not. Evaluation every
    102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Asterix-v0:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Asterix-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 15 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; full 6-action set (blines uses the minimal set: -v1 is the
    comparable id). Deviations: the MinAtar paper's torso (ppo.network minatar_conv: 3x3 conv, 16
    filters, then 128 ReLU units; blines uses a 2x256 MLP), 8 envs instead of 64 (one core;
    minibatch 128, an update every 1,024 steps), constant lr without blines' 5% warm-up, CleanRL's
    value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky actions (p 0.1) and has no
    1000-step episode cap, which gymnax does not. Evaluation every 102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Breakout-v1:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Breakout-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 28 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; minimal action set. Deviations: the MinAtar paper's torso
    (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128 ReLU units; blines uses a 2x256 MLP),
    8 envs instead of 64 (one core; minibatch 128, an update every 1,024 steps), constant lr without
    blines' 5% warm-up, CleanRL's value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky
    actions (p 0.1) and has no 1000-step episode cap, which gymnax does not. Evaluation every
    102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Breakout-v0:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Breakout-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 28 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; full 6-action set (blines uses the minimal set: -v1 is the
    comparable id). Deviations: the MinAtar paper's torso (ppo.network minatar_conv: 3x3 conv, 16
    filters, then 128 ReLU units; blines uses a 2x256 MLP), 8 envs instead of 64 (one core;
    minibatch 128, an update every 1,024 steps), constant lr without blines' 5% warm-up, CleanRL's
    value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky actions (p 0.1) and has no
    1000-step episode cap, which gymnax does not. Evaluation every 102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Freeway-v1:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Freeway-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 58 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; minimal action set. Deviations: the MinAtar paper's torso
    (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128 ReLU units; blines uses a 2x256 MLP),
    8 envs instead of 64 (one core; minibatch 128, an update every 1,024 steps), constant lr without
    blines' 5% warm-up, CleanRL's value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky
    actions (p 0.1) and has no 1000-step episode cap, which gymnax does not. Evaluation every
    102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Freeway-v0:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Freeway-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports PPO 58 at 10M steps): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; full 6-action set (blines uses the minimal set: -v1 is the
    comparable id). Deviations: the MinAtar paper's torso (ppo.network minatar_conv: 3x3 conv, 16
    filters, then 128 ReLU units; blines uses a 2x256 MLP), 8 envs instead of 64 (one core;
    minibatch 128, an update every 1,024 steps), constant lr without blines' 5% warm-up, CleanRL's
    value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky actions (p 0.1) and has no
    1000-step episode cap, which gymnax does not. Evaluation every 102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Seaquest-v1:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Seaquest-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports no Seaquest agent): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; minimal action set. Deviations: the MinAtar paper's torso
    (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128 ReLU units; blines uses a 2x256 MLP),
    8 envs instead of 64 (one core; minibatch 128, an update every 1,024 steps), constant lr without
    blines' 5% warm-up, CleanRL's value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky
    actions (p 0.1) and has no 1000-step episode cap, which gymnax does not. Evaluation every
    102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/Seaquest-v0:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6 agents/Seaquest-MinAtar/ppo.yaml,
    as summarised in shared/specs/minatar.md §8.3; blines reports no Seaquest agent): 128-step
    rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda 0.95, gamma 0.999, lr 5e-4, ent 0.01, vf
    0.5, grad clip 0.5, 10M steps; full 6-action set (blines uses the minimal set: -v1 is the
    comparable id). Deviations: the MinAtar paper's torso (ppo.network minatar_conv: 3x3 conv, 16
    filters, then 128 ReLU units; blines uses a 2x256 MLP), 8 envs instead of 64 (one core;
    minibatch 128, an update every 1,024 steps), constant lr without blines' 5% warm-up, CleanRL's
    value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky actions (p 0.1) and has no
    1000-step episode cap, which gymnax does not. Evaluation every 102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/SpaceInvaders-v1:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6
    agents/SpaceInvaders-MinAtar/ppo.yaml, as summarised in shared/specs/minatar.md §8.3; blines
    reports PPO 131 at 10M steps): 128-step rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda
    0.95, gamma 0.999, lr 5e-4, ent 0.01, vf 0.5, grad clip 0.5, 10M steps; minimal action set.
    Deviations: the MinAtar paper's torso (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128
    ReLU units; blines uses a 2x256 MLP), 8 envs instead of 64 (one core; minibatch 128, an update
    every 1,024 steps), constant lr without blines' 5% warm-up, CleanRL's value clipping and Adam
    eps 1e-5; this port keeps MinAtar's sticky actions (p 0.1) and has no 1000-step episode cap,
    which gymnax does not. Evaluation every 102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false

MinAtar/SpaceInvaders-v0:
  provenance: >-
    gymnax-blines MinAtar PPO (RobertTLange/gymnax-blines@3f029d6
    agents/SpaceInvaders-MinAtar/ppo.yaml, as summarised in shared/specs/minatar.md §8.3; blines
    reports PPO 131 at 10M steps): 128-step rollouts, 8 minibatches, 4 epochs, clip 0.2, lambda
    0.95, gamma 0.999, lr 5e-4, ent 0.01, vf 0.5, grad clip 0.5, 10M steps; full 6-action set
    (blines uses the minimal set: -v1 is the comparable id). Deviations: the MinAtar paper's torso
    (ppo.network minatar_conv: 3x3 conv, 16 filters, then 128 ReLU units; blines uses a 2x256 MLP),
    8 envs instead of 64 (one core; minibatch 128, an update every 1,024 steps), constant lr without
    blines' 5% warm-up, CleanRL's value clipping and Adam eps 1e-5; this port keeps MinAtar's sticky
    actions (p 0.1) and has no 1000-step episode cap, which gymnax does not. Evaluation every
    102,400 steps, 10 episodes.
  ppo:
    preset: gymnax_minatar
  train:
    total_steps: 10000000
    eval_every: 102400
    eval_episodes: 10
    checkpoint_every: 1024000
    normalize_observation: false
    normalize_reward: false
