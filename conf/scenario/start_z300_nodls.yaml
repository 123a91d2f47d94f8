# @package scenarios.start_z300_nodls
# §6.3.3: the same start with the plain inverse (no damping).
description: start z = 300 (passes q5 = 0 near z = 250), plain inverse
start_poses:
  - [255.0, 0.0, 300.0, 0.0, 90.0, 0.0]
control:
  dls: false
