# @package _global_
# Demo preset of `servonet-servo +demo=servo policy.coarse=... policy.refine=...`:
# one recorded run (endoscope + scene video) to a die placement between grid cells.
die: [237.5, -23.5, 0.0]
start: [255.0, 0.0, 195.0, 0.0, 90.0, 0.0]
