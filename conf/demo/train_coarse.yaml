# @package _global_
# Demo preset of `servonet-train +demo=train_coarse data.paths=[...]`: the CPU-sized
# net at 48 x 64 px (the die is ~5 px wide from the base pose, 48 px on the 640 x 480 frame).
defaults:
  - override /model: small
data:
  image_hw: [48, 64]
  augment:                # on top of the varied world (world=varied datasets)
    enabled: true
    colour_jitter: 0.1
    blur_sigma_px: 0.5
    shift_px: 0           # a shifted image with the same label teaches position blindness
  batch_size: 32
trainer:
  max_epochs: 8
