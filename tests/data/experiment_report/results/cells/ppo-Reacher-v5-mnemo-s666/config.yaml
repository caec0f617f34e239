algo: ppo
env: Reacher-v5
seed: 666
mnemo: true
