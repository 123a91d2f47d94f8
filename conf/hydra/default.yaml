# Hydra's own settings, shared by every servonet app (`- hydra: default` in a root config).
# Outputs go under runs/ (git-ignored); the working directory is never changed,
# so relative paths in configs are relative to where the command was started.
run:
  dir: runs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: runs/hydra/${hydra.job.name}/multirun/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
