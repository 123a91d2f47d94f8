# @package scenarios.blank
# Blank table (no die): the arm must not wander (ch. 7 blank-frame gating).
description: no die on the table; success = TCP travel <= success.blank_max_travel_mm
start_poses:
  - [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
die: false
max_duration_s: 10.0
