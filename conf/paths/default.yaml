# Where servonet writes (as lightning-hydra-template's configs/paths): every root config
# takes this group and the other configs interpolate ${paths.*}, so one override moves
# everything, e.g.  servonet-train paths.root_dir=/data/servonet ...
# Relative paths are relative to where the command starts (Hydra keeps the working directory).
defaults:
  - schema
  - _self_

root_dir: runs                                 # git-ignored in the repository
data_dir: ${.root_dir}/data                    # datasets (servonet-collect out=, data.paths)
cache_dir: ${.root_dir}/cache                  # decoded image caches of the DataModule
hydra_dir: ${.root_dir}/hydra                  # Hydra run and sweep folders of every app
mlflow_uri: sqlite:///${.root_dir}/mlflow.db   # MLflow tracking store; artifacts next to it (mlartifacts/)
