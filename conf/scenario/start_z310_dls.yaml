# @package scenarios.start_z310_dls
# §6.3.3: start high; the descent passes the wrist singularity q5 = 0. DLS on.
description: start z = 310 (passes q5 = 0), DLS inverse
start_poses:
  - [230.0, 0.0, 310.0, 0.0, 90.0, 0.0]
control:
  dls: true
