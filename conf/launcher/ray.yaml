# @package _global_
# Ray: each -m job a Ray task, on a local Ray (address null) or an existing cluster
# (hydra.launcher.ray.init.address=ray://head:10001 or auto). Every node needs this package installed.
#   servonet-train -m launcher=ray hydra.launcher.ray.init.address=auto data.paths=[DIR] ...
defaults:
  - override /hydra/launcher: ray

hydra:
  launcher:
    ray:
      init:
        address: null
        num_cpus: null     # a local Ray: cores it may use (null = all)
      remote:
        num_cpus: 1        # cores per job
