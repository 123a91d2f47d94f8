# The OpenCV die detector (schema: servonet.vision.DieDetectConfig): bright, unsaturated pixels,
# the largest blob. One set of thresholds for every user of it: the IBVS peer
# (baselines.<name>.ibvs), the reference view measured at export (reference_view.detect, stored in
# policy.json) and so the mount calibration, which detects with the policy's stored thresholds.
value_min: 170        # HSV V of die pixels, 0-255
saturation_max: 60    # HSV S upper bound, 0-255
min_area_px: 30       # smaller blobs: no die
morph_kernel_px: 3    # opening kernel (odd; 1 = none)
