# Where evaluation draws die placements (schema: servonet.evaluation.config.SamplingConfig).
# servonet-workspace draws `region` on the reachable arrival region and says whether it fits.
defaults:
  - default_schema
  - _self_

region:             # the die region: the coarse grid's cells (4 x 13 cells, 10 mm, around (255, 0))
  x_mm: [235.0, 275.0]
  y_mm: [-60.0, 60.0]
relative:           # die offset from the start pose's xy the coarse data covered
  x_mm: [-20.0, 20.0]
  y_mm: [-60.0, 60.0]
die_yaw_deg: [0.0, 0.0]
