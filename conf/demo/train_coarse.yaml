# @package _global_
# Demo preset of `servonet-train +demo=train_coarse data.paths=[...]`: the CPU-sized
# net at 72 x 96 px (the die is ~7 px wide from the base pose: enough to place it).
defaults:
  - override /model: small
data:
  image_hw: [48, 64]
  batch_size: 32
trainer:
  max_epochs: 8
