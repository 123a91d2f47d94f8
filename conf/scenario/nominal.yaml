# @package scenarios.nominal
description: start at the collection base pose, die fixed
start_poses:
  - [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
