# MAPPO settings per multi-agent task (applied by `mnemo train --algo mappo` by default, before
# --config and --set). Keys are the config keys of agents/train/config.h and
# agents/train/mappo_config_keys.h; every entry says where its values come from. The base
# (mappo.preset: spread) is MAPPOOptions::Spread(): the authors' Spread script, MLP variant
# (specs/mpe-mappo.md §B10; agents/mappo/mappo.h records the choices of §B11).

mpe/simple_spread:
  provenance: >-
    marlbenchmark/on-policy @ de66d7a, onpolicy/scripts/train_mpe_scripts/train_mpe_spread.sh with
    config.py's defaults (specs/mpe-mappo.md §B10): 3 agents / 3 landmarks, 128 rollout threads x
    25 steps, 20M env steps, ppo_epoch 10, 1 mini-batch, lr 7e-4 (actor and critic), Adam eps
    1e-5, clip 0.2, entropy 0.01, value loss coefficient 1, grad clip 10, gamma 0.99, lambda 0.95,
    Huber delta 10, clipped value loss, ValueNorm, hidden 64 x 2 (layer_N 1), Tanh (the script's
    store-false --use_ReLU), input LayerNorm, orthogonal init with gain 0.01. Deviation: the MLP
    variant (`mappo`) instead of the script's default rmappo (GRU: --preset rmappo). Evaluation (off
    in the script) every 25 iterations (80,000 env steps) with 10 deterministic episodes, as the
    runner's eval_interval 25; 2 vector-env threads.
  mappo:
    preset: spread
  train:
    total_steps: 20000000
    num_threads: 2
    eval_every: 80000
    eval_episodes: 10
    checkpoint_every: 320000

rmappo:
  provenance: >-
    marlbenchmark/on-policy @ de66d7a, onpolicy/scripts/train_mpe_scripts/train_mpe_spread.sh as
    the script runs it, with its default --algorithm_name rmappo (specs/mpe-mappo.md §B1, §B10):
    the mpe/simple_spread entry's settings plus the recurrent policy (GRU(64 -> 64) then LayerNorm
    after the MLP base, actor and critic, §B2; hidden states carried through the rollout and
    reset by the masks, §B3) trained on chunks of data_chunk_length 10 (config.py's default; 960
    chunks per iteration, 1 mini-batch, §B7).
  train:
    env_id: mpe/simple_spread
    total_steps: 20000000
    num_threads: 2
    eval_every: 80000
    eval_episodes: 10
    checkpoint_every: 320000
  mappo:
    preset: spread
    recurrent: true
    data_chunk_length: 10
