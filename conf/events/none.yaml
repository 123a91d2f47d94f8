# No scripted events.
defaults:
  - schema
  - _self_

name: none
die_moves: []
pushes: []
