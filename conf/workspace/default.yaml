# Workspace checks (schema: servonet.workspace.config.WorkspaceConfig). Every grid cell, start pose,
# die placement and placements file is checked against these before anything moves.
defaults:
  - default_schema
  - _self_

table:
  z_mm: 0.0              # table plane in the base frame (the simulated table top is at z = 0)
  clearance_mm: 5.0      # the TCP never goes below z_mm + clearance_mm (also the safety supervisor's floor)
joint_margin_deg: 1.0    # every checked pose keeps each joint this far inside the Meca500's own range
singularity:
  max_condition_number: 100.0   # unit-consistent J at start/hover/arrival poses (|J5| ~ 7 deg at [0, 90, 0])
  length_scale_mm: 100.0
approach_step_mm: 5.0    # the straight start -> arrival line is checked every 5 mm, IK seeded along it
seed_joints_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # home: the IK seed of the first pose
