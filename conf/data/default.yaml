# VelocityDataModule settings; the train app includes this as `- data: default`.
defaults:
  - schema
  - /clutter@augment.distractors: palette   # colours
  - _self_

paths: ['${paths.data_dir}/coarse'] # dataset folders (one or more; coarse and refine are separate datasets)
image_hw: [240, 320]      # network input H, W px (aspect of the 480x640 frames kept)
split: cell               # cell: whole trajectories held out | frame: seeded shuffle (thesis)
val_fraction: 0.2
seed: 0
batch_size: 10
num_workers: 0
cache_dir: ${paths.cache_dir}    # decoded uint8 caches <content-hash>_<H>x<W>.npy
cache_workers: 2          # PNG decoding threads while building a cache
augment:                  # train split only (ch. 7)
  enabled: false
  brightness: 0.1         # additive, image in [0, 1]
  contrast: 0.1           # factor 1 ± contrast
  colour_jitter: 0.0      # per-channel gain 1 ± this (white balance)
  blur_sigma_px: 0.0      # Gaussian blur sigma drawn in [0, this], px at image_hw
  shift_px: 4             # px at image_hw
  noise_std: 0.01         # Gaussian, image in [0, 1]
  distractors:            # objects drawn onto each augmented frame, kept off the die (issue 11's clutter)
    enabled: false
    probability: 0.8      # share of augmented frames that get any
    count: [1, 2]         # objects on such a frame
    distance_mm: [20.0, 70.0]   # centre to die centre on the table (as world.randomize.clutter)
    clearance_mm: 4.0
    radius_mm: [3.0, 14.0]
    height_mm: [2.0, 12.0]
    aspect: [0.4, 1.0]    # a box's short / long side
    shapes: [box, cylinder]
    # colours: the varied world's clutter palette, conf/clutter/palette.yaml (defaults list)
    shade: [0.4, 1.1]     # top-face brightness on the colour
    side_shade: [0.45, 0.8]   # side brightness on the top face's
    keep_out_px: 1.5      # least gap of any drawn pixel to the die's image, px at image_hw
    supersample: 4        # antialiasing
    tries: 20             # placements tried per object
