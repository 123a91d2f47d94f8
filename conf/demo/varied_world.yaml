# @package _global_
# Demo preset: every world.randomize factor on (ranges in conf/world/sim.yaml), so each
# collected trajectory and each evaluated episode has its own world drawn from its seed.
#   servonet-collect ... "+demo=[collect_coarse,varied_world]"
world:
  randomize:
    die: {enabled: true}
    light: {enabled: true}
    table: {enabled: true}
    camera: {enabled: true}
    latency: {enabled: true}
    mount: {enabled: true}
    clutter: {enabled: true}
