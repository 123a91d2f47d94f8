# @package _global_
# Thesis §6.1 capacity ladder: from a 10-filter / 50-hidden baseline up to the final
# coarse network, every rung in one MLflow experiment, tagged servonet.sweep=capacity
# and one servonet.sweep_id per sweep (servonet.tracking.sweep_tags).
#   servonet-train -m data.paths=[DIR] hparams_search=capacity
# Each sweep value merges into the model node (kernel_size and dropout stay).
defaults:
  - override /model: coarse

hydra:
  sweeper:
    params:
      model: >-
        {conv_filters:[10],dense_units:50},
        {conv_filters:[10,50,100],dense_units:100},
        {conv_filters:[10,50,100,180],dense_units:250},
        {conv_filters:[10,50,100,180,250],dense_units:500}
