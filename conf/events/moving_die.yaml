# Thesis §6.3.1: the die is displaced while the loop runs (times after the first tick, s).
defaults:
  - schema
  - _self_

name: moving_die
die_moves:
  - {t_s: 3.0, die: [236.0, 12.0, 0.0]}
  - {t_s: 6.0, die: [226.0, -8.0, 15.0]}
pushes: []
