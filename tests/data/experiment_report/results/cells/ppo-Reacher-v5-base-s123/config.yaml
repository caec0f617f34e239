algo: ppo
env: Reacher-v5
seed: 123
mnemo: false
