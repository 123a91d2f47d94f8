# The simulated cell with every variation factor on (ranges in world/sim.yaml's randomize):
# each collected trajectory and each evaluated episode gets its own world, drawn from its seed.
#   servonet-collect grid=coarse world=varied out=DIR
#   servonet-evaluate world=varied scenario=nominal ...
defaults:
  - sim
  - _self_

randomize:
  die: {enabled: true}
  light: {enabled: true}
  table: {enabled: true}
  camera: {enabled: true}
  latency: {enabled: true}
  mount: {enabled: true}
  clutter: {enabled: true}
