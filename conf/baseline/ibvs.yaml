# @package baselines.ibvs
# Classical IBVS peer: die found with OpenCV, centroid + area features,
# interaction-matrix law with adaptive gain, same control chain.
kind: ibvs
label: IBVS
ibvs:
  value_min: 170
  saturation_max: 60
  min_area_px: 30
  morph_kernel_px: 3
  teach_step_mm: 3.0
  gain_zero: 4.0
  gain_inf: 0.5
  gain_slope: 30.0
  move_timeout_s: 30.0
