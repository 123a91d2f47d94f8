# servonet-calibrate: the endoscope-mount calibration (after every (re)mount), JSON for control.mount_correction.
#   servonet-calibrate policy=runs/policies/refine out=runs/calibration/mount.json
#   servonet-calibrate robot=meca500 camera=usb ~world policy=models:/servonet-refine@champion out=...
defaults:
  - calibrate_schema
  - robot: sim
  - camera: sim
  - force_sensor: none
  - world: sim
  - control: default
  - paths: default
  - workspace: default  # every view checked before anything moves
  - hydra: default
  - _self_

policy: ???                              # the policy the approach ends with (its policy.json reference_view)
die_xy_mm: [255.0, 0.0]                  # the die under the TCP here (sim: placed; real arm: the operator)
orientation_deg: [0.0, 90.0, 0.0]
move_timeout_s: 30.0
out: ${paths.root_dir}/calibration/mount.json
