# @package _global_
# The three controllers side by side: baseline=all
defaults:
  - two_network
  - coarse_only
  - ibvs
