# @package scenarios.start_z310_nodls
# §6.3.3: the same start with the plain inverse (no damping).
description: start z = 310 (passes q5 = 0), plain inverse
start_poses:
  - [230.0, 0.0, 310.0, 0.0, 90.0, 0.0]
control:
  dls: false
