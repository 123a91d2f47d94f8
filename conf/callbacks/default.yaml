# Thesis §4.2.3: early stopping, LR on plateau (in the module), best-only checkpoint.
# After fit, train() loads the best checkpoint's weights back ("restore best weights").
early_stopping:
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: val_loss
  mode: min
  patience: 10
  min_delta: 0.0
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  monitor: val_loss
  mode: min
  save_top_k: 1
  save_last: false         # true keeps last.ckpt too (resume from the latest epoch)
  filename: best-{epoch:03d}-{val_loss:.6f}
  auto_insert_metric_name: false
  dirpath: null            # null → <out_dir>/checkpoints
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
progress_bar:               # a terminal: losses and MAE on the bar
  _target_: lightning.pytorch.callbacks.RichProgressBar
  leave: true
progress_lines:             # piped (CI, a log file): one line per epoch, one every interval_s inside
  _target_: servonet.training.progress.ProgressLines
  interval_s: 30.0
  when_piped_only: true
