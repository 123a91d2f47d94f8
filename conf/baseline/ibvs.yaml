# @package baselines.ibvs
# Classical IBVS peer: die found with OpenCV, centroid + area features,
# interaction-matrix law with adaptive gain, same control chain.
defaults:
  - /detect@ibvs: die   # the detector's thresholds (conf/detect/die.yaml)
  - _self_
kind: ibvs
label: IBVS
ibvs:
  teach_step_mm: 3.0
  gain_zero: 4.0
  gain_inf: 0.5
  gain_slope: 30.0
  move_timeout_s: 30.0
