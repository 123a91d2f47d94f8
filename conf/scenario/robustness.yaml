# @package _global_
# One scenario per world factor and one with all at once (issue 11): scenario=robustness
# (the start poses of start_y; each episode's world from its placement's seed).
defaults:
  - vary_die
  - vary_light
  - vary_table
  - vary_camera
  - vary_latency
  - vary_mount
  - vary_clutter
  - vary_all
