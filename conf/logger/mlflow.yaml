# MLflow through Lightning's logger. No server needed: a SQLite file under runs/.
# Remote tracking: logger.tracking_uri=http://mlflow.example:5000
_target_: lightning.pytorch.loggers.MLFlowLogger
tracking_uri: ${paths.mlflow_uri}
experiment_name: null      # null → servonet-<dataset kind> (meta.json "kind"), e.g. servonet-coarse
run_name: null             # null → <model choice>-c<filters>-d<dense units>
artifact_location: null    # null → <folder of the sqlite file>/mlartifacts (new experiments only)
log_model: false           # servonet logs the best checkpoint itself (artifact checkpoints/)
synchronous: true
