# @package _global_
# Demo preset of `servonet-collect grid=coarse +demo=collect_coarse`: the 4 x 13
# coarse grid widened to 4 x 15 cells (10 mm; y centres +-70, so the evaluation
# region's edge cells at y = +-60 are interior), at a faster MoveLin, one frame
# every 3 mm (neighbouring frames are near-duplicates), plus 10 % blank trajectories,
# each die anywhere in its cell (die_xy_jitter_mm: 5 = half the pitch), so the arrivals
# cover the die region x 235-275 instead of the row centres 240-270 (issue 11: dies past
# the outer rows' centres were held by the presence gate mid-way or at the start).
grid:
  cols: 15
  speed_mm_s: 30.0
  log_period_s: 0.1
blank_fraction: 0.1
die_xy_jitter_mm: 5.0
