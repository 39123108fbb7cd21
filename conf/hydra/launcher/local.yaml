# Local parallel runs: python experiments/train.py -m hydra/launcher=local seed=0,1
defaults:
  - joblib
  - _self_
n_jobs: 2
