# Data-parallel on every visible GPU of num_nodes nodes (one process per GPU).
# data.batch_size is per process; the effective batch is batch_size × devices × num_nodes.
# On a cluster, launch one copy per node (e.g. srun / torchrun sets the rank environment).
_target_: lightning.Trainer
accelerator: gpu
devices: -1
num_nodes: 1
strategy: ddp
sync_batchnorm: false
use_distributed_sampler: true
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
