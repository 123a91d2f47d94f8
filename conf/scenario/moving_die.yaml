# @package scenarios.moving_die
# §6.3.1: the die is displaced once during the approach (random 10-25 mm per episode).
description: die displaced 10-25 mm 3 s into the approach
start_poses:
  - [255.0, 0.0, 195.0, 0.0, 90.0, 0.0]
die_moves:
  - t_s: 3.0
    distance_mm: [10.0, 25.0]
