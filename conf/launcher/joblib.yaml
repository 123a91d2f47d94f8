# @package _global_
# Local parallel sweeps: every -m job in its own process (joblib's loky backend), n_jobs at a time.
#   servonet-train -m launcher=joblib hydra.launcher.n_jobs=2 data.paths=[DIR] model.dense_units=16,32
# Each job trains with torch_threads threads: n_jobs x torch_threads should not exceed the cores.
defaults:
  - override /hydra/launcher: joblib

torch_threads: 1
hydra:
  launcher:
    n_jobs: 2
