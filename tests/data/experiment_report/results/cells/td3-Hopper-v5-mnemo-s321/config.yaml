algo: td3
env: Hopper-v5
seed: 321
mnemo: true
