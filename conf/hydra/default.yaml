# Hydra's own settings, shared by every servonet app (`- hydra: default` in a root config).
# Outputs go under paths.hydra_dir (runs/hydra, git-ignored); the working directory is never changed,
# so relative paths in configs are relative to where the command was started.
run:
  dir: ${paths.hydra_dir}/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.hydra_dir}/${hydra.job.name}/multirun/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
