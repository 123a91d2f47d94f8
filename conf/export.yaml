# servonet-export: checkpoint -> policy folder (model.onnx, model.ts, policy.json) + parity check.
#   servonet-export checkpoint=runs/hydra/train/.../checkpoints/best-....ckpt out=runs/policies/coarse
#   servonet-export checkpoint=... out=... role=refine parity.dataset=runs/data/refine register=true
defaults:
  - export_schema
  - paths: default
  - hydra: default
  - detect@reference_view.detect: die
  - _self_

checkpoint: ???
out: ???
role: null          # coarse|refine; null = the training dataset's kind
run_id: null        # training MLflow run id; null = from the run's metrics.json
opset: 18           # >= 17 (18 is the torch.export-based exporter's native opset)
threads: 1
log_model: true     # log an MLflow onnx model in the training run (registry.tracking_uri)
register: false     # true: also register it as servonet-<role>, alias below
parity:
  dataset: null     # null = the training run's first data path (config.yaml)
  frames: 16
  tolerance: 1.0e-4
presence:           # the "no target, no motion" gate measured on the training data (policy.json presence)
  enabled: true
  frames: 300       # at most this many blank and this many die frames
  die_above_z_mm: 40.0  # a coarse policy's range: control.switching.refine_below_mm
  die_quantile: 0.01    # threshold = (blank max + this quantile of the die norms) / 2
  seed: 0
registry:
  alias: champion
  tracking_uri: ${paths.mlflow_uri}
  experiment: servonet-export
reference_view:     # the die's image with the TCP over it, from the training data (for servonet-calibrate)
  enabled: true
  required: false   # true: fail the export when the data cannot give it (false: exported without, said so)
  heights_above_arrival_mm: [0.0, 8.0, 16.0]   # z_a and two heights above it (the calibration views)
  band_mm: 1.0      # frames within this TCP height of each
  radius_mm: 3.0    # ... and within this xy distance of their die
  min_frames: 10
  trim_mads: 3.0
  # detect: the die detector's thresholds, from conf/detect/die.yaml (the IBVS peer's too)
