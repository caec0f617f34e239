algo: td3
env: Hopper-v5
seed: 123
mnemo: false
