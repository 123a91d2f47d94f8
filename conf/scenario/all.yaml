# @package _global_
# Every §6.3 scenario: scenario=all
defaults:
  - nominal
  - start_y
  - moving_die
  - start_z310_dls
  - start_z310_nodls
  - push
  - blank
