algo: ppo
env: Reacher-v5
seed: 321
mnemo: true
