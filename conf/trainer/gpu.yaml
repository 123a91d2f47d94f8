# One GPU. "warn": some CUDA kernels (max-pool backward) have no deterministic version.
_target_: lightning.Trainer
accelerator: gpu
devices: 1
max_epochs: 100
min_epochs: 1
deterministic: warn
precision: 32-true
check_val_every_n_epoch: 1
log_every_n_steps: 10
fast_dev_run: false
limit_train_batches: 1.0
limit_val_batches: 1.0
enable_model_summary: true
