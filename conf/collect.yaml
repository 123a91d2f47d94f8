# servonet-collect: grid-scan dataset collection (thesis §4.1).
#   servonet-collect grid=coarse out=runs/data/coarse
#   servonet-collect grid=refine out=runs/data/refine
#   servonet-collect grid=coarse grid.rows=2 grid.cols=2 grid.speed_mm_s=60 out=DIR
#   servonet-collect grid=coarse world.randomize.light.enabled=true out=DIR   # a varied world per trajectory
# Rerunning the same command resumes an interrupted collection.
defaults:
  - collect_schema
  - grid: coarse
  - robot: sim
  - camera: sim
  - force_sensor: none
  - world: sim
  - paths: default
  - workspace: default  # checked before anything moves (servonet.workspace)
  - hydra: default
  - _self_

out: ${paths.data_dir}/${grid.kind}
seed: 0
die_yaw_deg: 0.0          # nominal die yaw at every cell, deg
die_yaw_jitter_deg: 0.0   # uniform jitter half-width, deg (ch. 7)
die_xy_jitter_mm: 0.0     # each die (and its hover pose) uniform within this of its cell centre in x and y, mm (<= step / 2)
blank_fraction: 0.0       # extra die-absent trajectories (zero label) per grid cell (ch. 7)
png_compression: 1        # zlib level 0-9 (1 = fast)
png_filter: none          # PNG row filter: none (fast) | sub | up | avg | paeth | all (libpng adaptive)
writer_queue: 64          # frames buffered for the PNG writer thread
fsync: true               # fsync labels.csv at each committed trajectory
workers: null             # recording processes; null = one per core on the sim, 1 on hardware
move_timeout_s: 120.0     # limit for each MovePose / MoveLin, s
progress: true            # rich progress bar

