# @package _global_
# Every §6.3 scenario: scenario=all
defaults:
  - nominal
  - start_y
  - moving_die
  - start_z300_dls
  - start_z300_nodls
  - push
  - blank
