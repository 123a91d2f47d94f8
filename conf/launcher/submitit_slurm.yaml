# @package _global_
# SLURM: each -m job one sbatch job (submitit), logs under <sweep dir>/.submitit.
#   servonet-train -m launcher=submitit_slurm hydra.launcher.partition=gpu trainer=gpu data.paths=[DIR] ...
# With trainer=ddp on several GPUs set tasks_per_node = trainer.devices (one task per GPU).
defaults:
  - override /hydra/launcher: submitit_slurm

hydra:
  launcher:
    timeout_min: 240
    cpus_per_task: 4
    gpus_per_node: null
    tasks_per_node: 1
    nodes: 1
    mem_gb: 16
    partition: null        # the cluster's partition (sbatch --partition)
    account: null          # sbatch --account
    array_parallelism: 8   # jobs of the sweep running at once
