# @package baselines.coarse_only
# One network (the coarse one) all the way down (thesis 6.1).
kind: coarse_only
label: coarse-only
