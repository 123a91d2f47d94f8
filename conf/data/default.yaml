# VelocityDataModule settings; the train app includes this as `- data: default`.
defaults:
  - schema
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
