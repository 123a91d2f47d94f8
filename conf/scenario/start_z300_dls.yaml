# @package scenarios.start_z300_dls
# §6.3.3: start high; the descent passes the wrist singularity q5 = 0. DLS on.
description: start z = 300 (passes q5 = 0 near z = 250), DLS inverse
start_poses:
  - [255.0, 0.0, 300.0, 0.0, 90.0, 0.0]
control:
  dls: true
