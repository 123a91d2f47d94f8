# @package baselines.two_network
# Coarse network above h, refine network below (thesis 4.1.3).
kind: two_network
label: two-network
