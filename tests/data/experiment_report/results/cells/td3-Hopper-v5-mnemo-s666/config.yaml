algo: td3
env: Hopper-v5
seed: 666
mnemo: true
