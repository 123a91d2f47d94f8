# Single-process CPU training; deterministic kernels (cheap on CPU) so seeded reruns repeat.
_target_: lightning.Trainer
accelerator: cpu
devices: 1
max_epochs: 100          # thesis: ≤ 100 epochs, early stopping usually ends sooner
min_epochs: 1
deterministic: true
precision: 32-true
check_val_every_n_epoch: 1
log_every_n_steps: 10
fast_dev_run: false
limit_train_batches: 1.0
limit_val_batches: 1.0
enable_model_summary: true
