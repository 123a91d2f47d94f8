# servonet-train: fits the velocity CNN on grid-scan datasets (thesis §4.2, §6.1–6.2),
# tracked in MLflow. Examples:
#   servonet-train data.paths=[runs/data/coarse] model=coarse
#   servonet-train data.paths=[DIR] model=small data.image_hw=[96,128] trainer.max_epochs=5
#   servonet-train -m data.paths=[DIR] model=small model.dense_units=16,32
#   servonet-train -m data.paths=[DIR] hparams_search=capacity
#   servonet-train data.paths=[DIR] ckpt_path=runs/hydra/.../checkpoints/best-....ckpt   # resume
defaults:
  - train_schema
  - _self_
  - data: default
  - model: coarse
  - trainer: cpu
  - logger: mlflow
  - callbacks: default
  - hparams_search: null
  - launcher: null        # joblib | submitit_local | submitit_slurm | ray (the cluster extra)
  - paths: default
  - hydra: default

seed: 0
torch_threads: null     # CPU intra-op threads; null = torch default (one per core)
ckpt_path: null
out_dir: null
tags: {}                # extra MLflow run tags (servonet's own are servonet.*)
system_metrics_s: 10.0  # MLflow system metrics (system/*) sampling period, s; null = off
optim:
  lr: 1.0e-3            # Adam (thesis §4.2.4)
  plateau_factor: 0.5   # ReduceLROnPlateau on val_loss
  plateau_patience: 5   # epochs
  min_lr: 1.0e-6
plots:
  enabled: true
  scatter_max_points: 2000
  dpi: 110
