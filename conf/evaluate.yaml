# servonet-evaluate: many sim episodes on the simulated clock, metrics and a report.
#   servonet-evaluate policy.coarse=DIR policy.refine=DIR out=DIR
#   servonet-evaluate ... baseline=[coarse_only,two_network,ibvs] scenario=all
#   servonet-evaluate ... placements=FILE.csv   (die_x,die_y,die_yaw,start_x,start_y,start_z[,seed])
defaults:
  - evaluate_schema
  - robot: sim
  - camera: sim
  - force_sensor: sim    # reads zero unless a scenario schedules a push
  - world: sim
  - control: default
  - sampling: default   # the die region and windows (conf/sampling; servonet-workspace draws it)
  - scenario: [nominal]
  - baseline: [two_network]
  - paths: default
  - workspace: default  # checked before anything moves (servonet.workspace)
  - hydra: default
  - _self_

policy:
  coarse: null
  refine: null
episodes: 50          # per scenario and baseline
seed: 0
placements: null
success:             # a die episode succeeds when it reached the die (control.success_threshold_mm)
  blank_max_travel_mm: 5.0
max_duration_s: 60.0
move_timeout_s: 60.0
out: ${paths.root_dir}/evaluate/${now:%Y-%m-%d_%H-%M-%S}
progress: true
workers: 1            # episode processes (sim only; null = one per core): the same report as serial
ray:
  address: null       # local | auto | ray://head:10001: episodes on Ray actors (workers of them)
  num_cpus: null      # cores of a local Ray (null: all)
  cpus_per_worker: 1.0
mlflow:
  enabled: true
  tracking_uri: ${paths.mlflow_uri}
  experiment: servonet-evaluate
  run_name: ""
