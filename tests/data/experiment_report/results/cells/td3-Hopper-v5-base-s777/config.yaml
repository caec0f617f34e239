algo: td3
env: Hopper-v5
seed: 777
mnemo: false
