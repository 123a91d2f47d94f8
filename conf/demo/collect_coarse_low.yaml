# @package _global_
# Demo preset of `servonet-collect grid=coarse +demo=collect_coarse_low`: the same
# 4 x 15 cells approached from a lower base pose (z = 100). From the usual base pose
# the lines to the cells only cover lateral offsets up to 70 * (z - 17) / 173 mm at
# height z; a path that lags behind them (the coarse net's bias toward the mean) is
# outside the data. The lower start covers twice the offsets at the same height
# (thesis §4.5.2: moving the TCP is the same view as moving the die). The demo collects
# it in the nominal world, with blanks too: the nominal table then is in the data
# (without it the coarse net's output on a blank nominal table was 0.8, as with the die).
grid:
  cols: 15
  base_pose: [255.0, 0.0, 100.0, 0.0, 90.0, 0.0]
  speed_mm_s: 30.0
  log_period_s: 0.1
blank_fraction: 0.1
die_xy_jitter_mm: 5.0       # as conf/demo/collect_coarse.yaml
