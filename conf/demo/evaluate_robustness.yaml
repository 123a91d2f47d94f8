# @package _global_
# Demo preset of `servonet-evaluate +demo=evaluate_robustness policy.coarse=... policy.refine=...`:
# one scenario per world variation factor and one with all at once (scenario=robustness;
# each episode's world drawn from its placement's seed), the two-network scheme and
# IBVS side by side, at the demo's gains; in vary_mount and vary_all the networks run the
# mount calibration per episode (the scenarios' calibrate_mount). The demo runs 6 unseen placements per
# scenario; the issue-11 check runs 50 (episodes=50), in two processes.
defaults:
  - override /scenario: robustness
  - override /baseline: [two_network, ibvs]
episodes: 6
seed: 2027
workers: 2
control:
  gains:
    coarse: {linear_mm_s: 30.0}
    refine: {linear_mm_s: 10.0}
