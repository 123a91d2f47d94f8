# servonet-data: dataset tools.
#   servonet-data check DIR      (= servonet-data cmd=check dir=DIR)
#   servonet-data stats DIR      (= servonet-data cmd=stats dir=DIR)
defaults:
  - data_tools_schema
  - paths: default
  - hydra: default
  - _self_

decode: true              # check: decode every PNG and verify its CRC-32 (false: headers/tails only)
stats:
  out_dir: ""             # empty: the Hydra run folder (runs/hydra/servonet-data/...)
  sheet_trajectories: 8
  sheet_frames: 6
  thumb_hw: [120, 160]
  bins: 41
