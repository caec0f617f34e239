# smoke: the pipeline end to end in well under a minute on two cores (CI runs it: run, kill,
# resume, report). TD3 and PPO on Pendulum-v1, two seeds, with and without Mnemo: 8 cells.
# The budgets are far too small to learn anything; the numbers prove only that the files flow.
# Measured (Release, one core each): TD3 3000 steps ~1.1 s (+Mnemo-G ~1.6 s), PPO 8192 steps
# ~0.2 s: ~6 s of work, ~3-4 s with --jobs 2.
name: smoke
seeds: [123, 321]
protocol:
  eval_every: 1000
  eval_episodes: 3
  checkpoint_every: 600
resources: {cpus: 1, mem: 1G, time: "00:10:00"}
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 3000
    set: {td3.learning_starts: 1000}
  - algo: ppo
    envs: [Pendulum-v1]
    steps: 8192
