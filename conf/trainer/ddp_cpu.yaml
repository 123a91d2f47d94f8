# Data-parallel on CPU processes of this machine (lightning-hydra-template's ddp_sim): the DDP
# code path (gradient all-reduce over gloo, distributed sampler, rank-0-only records) without a GPU.
# ddp_spawn starts the workers from this process, so it runs under Hydra, -m sweeps and pytest alike.
#   servonet-train trainer=ddp_cpu trainer.devices=2 ...
_target_: lightning.Trainer
accelerator: cpu
devices: 2
num_nodes: 1
strategy: ddp_spawn
use_distributed_sampler: true
max_epochs: 100
min_epochs: 1
deterministic: true
precision: 32-true
check_val_every_n_epoch: 1
log_every_n_steps: 10
fast_dev_run: false
limit_train_batches: 1.0
limit_val_batches: 1.0
enable_model_summary: true
