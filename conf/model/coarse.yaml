# Coarse network, thesis §6.1: five conv blocks + 2×2 max-pool, dense 500 ReLU, linear 6.
defaults:
  - schema
  - _self_
conv_filters: [10, 50, 100, 180, 250]
kernel_size: 3
dense_units: 500
dropout: 0.3
