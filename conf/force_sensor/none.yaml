# No force sensor.
defaults:
  - none_schema
  - _self_

kind: none
