# servonet-servo: one closed-loop run with exported policies, recorded in `out`.
#   servonet-servo policy.coarse=runs/policies/coarse policy.refine=runs/policies/refine die=[232,6,0]
#   servonet-servo policy.coarse=models:/servonet-coarse@champion ... start=[255,0,300,0,90,0] dls=false
#   servonet-servo ... events=push force_sensor=sim      # §6.3.4;  events=moving_die  # §6.3.1
#   servonet-servo ... viewer=rerun                      # live in a Rerun viewer (viewer=rrd: saved .rrd)
#   servonet-servo robot=meca500 camera=usb force_sensor=bota ~world ...   # hardware (no sim world)
defaults:
  - servo_schema
  - robot: sim
  - camera: sim
  - force_sensor: none
  - world: sim
  - control: default
  - events: none
  - paths: default
  - workspace: default  # checked before anything moves (servonet.workspace)
  - hydra: default
  - _self_

policy:
  coarse: ???
  refine: null
die: [255.0, 0.0, 0.0]                  # [x_mm, y_mm, yaw_deg]; null: leave the scene as it is
start: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]   # MovePose here first; null: start where the arm is
out: ${paths.root_dir}/servo/${now:%Y-%m-%d_%H-%M-%S}
dls: true
start_timeout_s: 60.0
viewer: null            # rerun: live Rerun viewer | rrd: <out>/servo.rrd | /path/run.rrd (replay: rerun FILE)
progress_s: 2.0         # a progress line every this many wall seconds; null = quiet
control:
  dls: ${dls}
record:
  video: true
  scene_video: true
  video_every: 1
  overlay: true         # predicted velocity and loop state drawn on endoscope.mp4
  plots: true
  mlflow: true
  tracking_uri: ${paths.mlflow_uri}
  experiment: servonet-servo
