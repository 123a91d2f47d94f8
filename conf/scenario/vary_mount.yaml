# @package scenarios.vary_mount
# Robustness (issue 11): each episode's world drawn from its placement's seed with
# the world.randomize factor(s) named in vary (ranges in conf/world/sim.yaml).
description: "endoscope tilted up to 2 deg and offset up to 1 mm, unknown to the controller"
start_poses:
  - [255.0, -60.0, 195.0, 0.0, 90.0, 0.0]
  - [255.0, 0.0, 195.0, 0.0, 90.0, 0.0]
  - [255.0, 30.0, 195.0, 0.0, 90.0, 0.0]
vary: [mount]
calibrate_mount: true    # the network baselines calibrate the mount per episode (servonet-calibrate), as a user does after mounting
