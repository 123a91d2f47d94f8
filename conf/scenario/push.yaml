# @package scenarios.push
# §6.3.4: an operator push during the approach; the admittance branch takes over
# while the filtered force exceeds f_S, then hands back to the CNN.
# (control's PushEvent: times after the first tick, force in the base frame.)
description: 3 N sideways push (base y) for 1 s, 2 s into the approach
start_poses:
  - [255.0, 0.0, 195.0, 0.0, 90.0, 0.0]
pushes:
  - t_start_s: 2.0
    t_end_s: 3.0
    force_n: [0.0, 3.0, 0.0]
    torque_nm: [0.0, 0.0, 0.0]
    ramp_s: 0.1
    frame: base
