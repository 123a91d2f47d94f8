# @package _global_
# Demo preset of `servonet-collect grid=refine +demo=collect_refine`: 14 x 14 cells
# at a 2.5 mm pitch (+-16.25 mm around the target: room for the coarse hand-over
# error at h = 40 mm, p95 ~7.5 mm nominal but 10-16 mm beside a large white or grey
# distractor in the varied world; issue 11: at 1.5 mm, +-9.75 mm, those landed 1-6 mm
# off; at 2.5 mm vary_all 98 % of 50 and nominal p95 0.110 mm against 0.188, the same
# 9 708 frames at 0.5 mm a frame), from z = 40 at a faster MoveLin, one frame every 1 mm
# (5 276 frames, plus conf/demo/collect_refine_low.yaml's 3 080).
grid:
  rows: 14
  cols: 14
  step_mm: 2.5
  speed_mm_s: 10.0
  log_period_s: 0.1
