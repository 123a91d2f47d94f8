# @package _global_
# Demo preset of `servonet-evaluate +demo=evaluate policy.coarse=... policy.refine=...`:
# the §6.3.2 start poses (y in {-60, 0, 30}), 51 unseen placements for the two-network
# scheme under the thesis law and under the fast law (two_network_fk: the same pair, FK's height,
# the yaw and, below the hand-over, the position from the die's image; issue 12), the first 9 of
# them for coarse-only and IBVS side by side; the thesis law's unit directions driven at twice
# the collection speeds (30 / 10 mm/s: same paths and errors as 15 / 5 mm/s within noise, half
# the simulated time).
defaults:
  - override /scenario: [start_y]
  - override /baseline: [two_network, two_network_fk, coarse_only, ibvs]
episodes: 51
seed: 2026
workers: 2             # episode processes: the same report as serial (tests/test_eval_parallel.py), on the demo's 2 free cores
baselines:
  coarse_only:
    episodes: 9
  ibvs:
    episodes: 9
control:
  gains:
    coarse: {linear_mm_s: 30.0}
    refine: {linear_mm_s: 10.0}
