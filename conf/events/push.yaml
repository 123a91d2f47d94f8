# Thesis §6.3.4: an operator pushes the end-effector sideways during the approach
# (base-frame force; needs force_sensor=sim). 3 N > f_S = 1 N: the admittance branch
# takes over and yields at F/D = 30 mm/s, then hands back to the CNN.
defaults:
  - schema
  - _self_

name: push
die_moves: []
pushes:
  - {t_start_s: 3.0, t_end_s: 4.0, force_n: [0.0, 3.0, 0.0], torque_nm: [0.0, 0.0, 0.0], ramp_s: 0.1, frame: base}
