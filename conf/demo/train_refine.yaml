# @package _global_
# Demo preset of `servonet-train +demo=train_refine data.paths=[...]`: the CPU-sized
# net at 48 x 64 px (near the die, 1 mm is ~4 px at this size).
defaults:
  - override /model: small
data:
  image_hw: [48, 64]
  augment:                # on top of the varied world (world=varied datasets)
    enabled: true
    colour_jitter: 0.1
    blur_sigma_px: 0.5
    shift_px: 0           # a shifted image with the same label teaches position blindness
    distractors:          # clutter drawn off the die (conf/data/default.yaml, servonet.data.distractors)
      enabled: true
  batch_size: 32
trainer:
  max_epochs: 8
