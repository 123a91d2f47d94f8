# Refine network, thesis §6.2: six conv blocks + 2×2 max-pool, dense 2000 ReLU, linear 6.
defaults:
  - schema
  - _self_
conv_filters: [10, 50, 100, 200, 500, 1000]
kernel_size: 3
dense_units: 2000
dropout: 0.3
