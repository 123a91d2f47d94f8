# @package _global_
# Tunes learning rate, head dropout and batch size with Hydra's Optuna sweeper (TPE),
# minimising the best val_loss that train() returns.
#   servonet-train -m data.paths=[DIR] hparams_search=optuna hydra.sweeper.n_trials=20
defaults:
  - override /hydra/sweeper: optuna

hydra:
  sweeper:
    direction: minimize
    study_name: servonet-optuna
    storage: null            # e.g. sqlite:///runs/optuna.db to share/resume a study
    n_trials: 20
    n_jobs: 1
    sampler:
      seed: ${seed}
    params:
      optim.lr: tag(log, interval(1e-4, 1e-2))
      model.dropout: interval(0.3, 0.5)
      data.batch_size: choice(8, 10, 16, 32)
