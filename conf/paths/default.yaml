# Where servonet writes (as lightning-hydra-template's configs/paths): every root config
# takes this group and the other configs interpolate ${paths.*}, so one override moves
# everything, e.g.  servonet-train paths.root_dir=/data/servonet ...
# root_dir is absolute whatever the working directory (servonet.paths.runs_root): $SERVONET_ROOT,
# else <checkout>/runs for a source checkout, else ~/.local/share/servonet for an installed wheel.
# A relative path given as an override is relative to where the command starts.
defaults:
  - schema
  - _self_

root_dir: ${servonet.root:}                    # <checkout>/runs, git-ignored
data_dir: ${.root_dir}/data                    # datasets (servonet-collect out=, data.paths)
cache_dir: ${.root_dir}/cache                  # decoded image caches of the DataModule
hydra_dir: ${.root_dir}/hydra                  # Hydra run and sweep folders of every app
mlflow_uri: sqlite:///${.root_dir}/mlflow.db   # MLflow tracking store; artifacts next to it (mlartifacts/)
