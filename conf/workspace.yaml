# servonet-workspace: where the arm can arrive, drawn with a grid's cells and the evaluation region.
#   servonet-workspace                                   # the coarse grid, the default evaluation region
#   servonet-workspace grid=refine map.step_mm=1         # another grid
#   servonet-workspace grid.center_x_mm=230 "sampling.region.x_mm=[210,250]"   # the thesis's region
#   servonet-workspace map.approach=true                 # also check the line from the base pose per sample
# Arrival height, orientation and approach start are the grid's (grid.z_arrival_mm, grid.base_pose).
defaults:
  - workspace_schema
  - grid: coarse
  - sampling: default
  - workspace: default
  - paths: default
  - hydra: default
  - _self_

map:
  x_mm: [150.0, 350.0]     # table window mapped, base frame
  y_mm: [-160.0, 160.0]
  step_mm: 2.5             # sample pitch: the rectangle's edges are known to one step
  approach: false          # true: also check the straight line from grid.base_pose to every sample (slower)
out: ${paths.root_dir}/workspace/${now:%Y-%m-%d_%H-%M-%S}
