# CPU-sized network for tests and the demo (pair it with a reduced input,
# e.g. data.image_hw=[96,128]; needs H, W >= 16).
defaults:
  - schema
  - _self_
conv_filters: [8, 16, 32, 32]
kernel_size: 3
dense_units: 64
dropout: 0.1
