# @package _global_
# Demo preset of `servonet-train +demo=train_refine data.paths=[...]`: the CPU-sized
# net at 48 x 64 px (near the die, 1 mm is ~4 px at this size).
defaults:
  - override /model: small
model:                    # twice as wide in its last layers, as the coarse preset (vary_all 94 % vs 92 %,
  conv_filters: [16, 32, 64, 64] # nominal 200 p95 0.242 vs 0.306 mm, README Results)
  dense_units: 128
data:
  image_hw: [48, 64]
  augment:                # on top of the varied world (world=varied datasets)
    enabled: true
    colour_jitter: 0.1
    blur_sigma_px: 0.5
    shift_px: 0           # a shifted image with the same label teaches position blindness
    rotate_deg: 45        # as the coarse net (conf/demo/train_coarse.yaml): the loop turns the fingers
    # no pasted distractors (data.augment.distractors): with the wide coarse net they changed nothing
    # measurable in the refine net (vary_clutter 100 % of 50 either way, p95 0.272 / 0.283 mm) and its
    # demo stage took 172 s with them, 129 s without (the 2-core machine, 2026-12-21)
  batch_size: 32
trainer:
  max_epochs: 8
torch_threads: 1         # side by side with the coarse net, a core each (conf/demo/train_coarse.yaml)
