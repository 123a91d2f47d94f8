# @package _global_
# Demo preset of `servonet-collect grid=refine +demo=collect_refine_low`: the refine preset's
# 14 x 14 cells (conf/demo/collect_refine.yaml) approached from a lower base pose (z = 25, 8 mm
# above z_a) in other worlds (seed 1). From z = 40 a line to a cell descends 23 mm while it moves at
# most 16.25 mm aside, so near z_a the refine data only holds lateral offsets up to ~0.7x the
# height left (1.0x on a diagonal); a hand-over 7-17 mm off (beside a large distractor)
# arrived 0.5-17 mm off, still closing (issue 11). From z = 25 the same cells cover offsets
# up to 2x the height left (2.9x on a diagonal): the coarse preset's low set (thesis §4.5.2)
# at the refine scale.
defaults:
  - collect_refine
  - _self_
grid:
  base_pose: [255.0, 0.0, 25.0, 0.0, 90.0, 0.0]
seed: 1                   # other worlds than the z = 40 set's (each trajectory's is drawn from the seed)
