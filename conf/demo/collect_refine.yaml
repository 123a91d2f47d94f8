# @package _global_
# Demo preset of `servonet-collect grid=refine +demo=collect_refine`: 14 x 14 cells
# at a 1.5 mm pitch (+-9.75 mm around the target: room for the coarse hand-over
# error at h = 40 mm, whose p95 is ~7.5 mm and max ~9.1 mm over 200 placements),
# from z = 40 at a faster MoveLin, one frame every 0.5 mm.
grid:
  rows: 14
  cols: 14
  step_mm: 1.5
  speed_mm_s: 10.0
  log_period_s: 0.05
