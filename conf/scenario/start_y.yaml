# @package scenarios.start_y
# §6.3.2: three start poses displaced along y (episodes cycle through them);
# the die is drawn where the coarse data saw it relative to the camera.
description: start y in {-60, 0, 30} at z = 195 (thesis 6.3.2)
start_poses:
  - [255.0, -60.0, 195.0, 0.0, 90.0, 0.0]
  - [255.0, 0.0, 195.0, 0.0, 90.0, 0.0]
  - [255.0, 30.0, 195.0, 0.0, 90.0, 0.0]
