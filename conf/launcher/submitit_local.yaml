# @package _global_
# The SLURM launcher's local executor: each -m job a submitit subprocess with its own logs under
# <sweep dir>/.submitit, as on a cluster (try a sweep here before launcher=submitit_slurm).
#   servonet-train -m launcher=submitit_local data.paths=[DIR] model.dense_units=16,32
defaults:
  - override /hydra/launcher: submitit_local

hydra:
  launcher:
    timeout_min: 60
    cpus_per_task: 1
    tasks_per_node: 1
    nodes: 1
    mem_gb: 4
