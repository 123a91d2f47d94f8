# @package _global_
# Demo preset of `servonet-train +demo=train_coarse data.paths=[...]`: the CPU-sized
# net at 48 x 64 px (the die is ~5 px wide from the base pose, 48 px on the 640 x 480 frame),
# twice as wide in its last layers (issue 11's clutter: with distractors pasted per frame,
# vary_clutter 90 % -> 100 % of 50, README Results), and distractors drawn onto its frames.
defaults:
  - override /model: small
model:
  conv_filters: [16, 32, 64, 64]
  dense_units: 128
data:
  image_hw: [48, 64]
  augment:                # on top of the varied world (world=varied datasets)
    enabled: true
    brightness: 0.25      # 2.5x / 3x the defaults' ranges: the world's light x gain spans 0.45-1.8x (on the
    contrast: 0.3         # demo's data: held-out val_loss 0.00116 vs 0.00159; vary_all 94 vs 92 % of 50)
    colour_jitter: 0.1
    blur_sigma_px: 0.5
    shift_px: 0           # a shifted image with the same label teaches position blindness
    rotate_deg: 45        # the sample turned as by a tool yaw in +-45 deg, its label with it: the fast law
                          # turns the fingers to the die (control.image_yaw; vary_all 99.5 vs 98.5 % of 200)
    distractors:          # clutter drawn off the die (conf/data/default.yaml, servonet.data.distractors)
      enabled: true
  batch_size: 32
trainer:
  max_epochs: 8
torch_threads: 1         # scripts/demo.sh trains the two nets side by side, a core each: at 2 threads one
                         # net used ~1.1 cores (coarse: 16 s an epoch vs 19 s at 1 thread, 2026-12-24)
