# @package _global_
# Demo preset of `servonet-collect grid=refine +demo=collect_refine`: 12 x 12 cells
# at a 1.5 mm pitch (+-8.25 mm around the target: room for the coarse hand-over
# error at h = 40 mm), from z = 40 at a faster MoveLin, one frame every 0.5 mm.
grid:
  rows: 12
  cols: 12
  step_mm: 1.5
  speed_mm_s: 10.0
  log_period_s: 0.05
