# Simulated Meca500 cell (schema: servonet.sim.config.WorldConfig).
defaults:
  - sim_schema
  - /clutter@randomize.clutter: palette   # colours
  - _self_

kind: sim
substep_s: 0.002          # fixed integration step of the simulated clock, s
realtime: false           # true: SimClock.sleep also waits wall time

endoscope:
  width_px: 640
  height_px: 480
  fov_diag_deg: 67.0      # nominal FOV, taken as diagonal; fovy is derived (43.3 deg)
  offset_tool_mm: [-26.0, 0.0, 0.0]   # lens in the TCP frame: 26 mm above the TCP at [0,90,0]
  tilt_deg: 0.0           # rotation of the optical axis about tool y
  znear_mm: 1.0

led:
  diffuse: [0.9, 0.9, 0.85]
  cutoff_deg: 70.0
  exponent: 2.0
  attenuation: [1.0, 0.0, 0.0]

scene_camera:
  pos_mm: [560.0, -460.0, 380.0]
  target_mm: [170.0, 0.0, 120.0]
  fovy_deg: 45.0
  width_px: 640
  height_px: 480

table:
  size_mm: [800.0, 800.0]
  centre_xy_mm: [150.0, 0.0]
  builtin: checker        # checker | gradient | flat | none (untextured, ~40 % faster on llvmpipe)
  rgb1: [0.32, 0.36, 0.42]
  rgb2: [0.26, 0.30, 0.35]
  texrepeat: [40.0, 40.0]
  texture_px: 256

lighting:
  overhead_diffuse: [0.35, 0.35, 0.35]
  overhead_dir: [-0.3, 0.3, -1.0]
  headlight_ambient: [0.12, 0.12, 0.12]
  headlight_diffuse: [0.25, 0.25, 0.25]

die:
  size_mm: 16.0
  rgba: [0.97, 0.97, 0.95, 1.0]
  pip_rgba: [0.08, 0.08, 0.1, 1.0]
  pip_radius_mm: 1.5
  pip_spacing_mm: 4.2
  pip_proud_mm: 0.15
  pip_segments: 28        # sides of each pip (polygon prism mesh; 28 = MuJoCo cylinder outline)

gripper:
  finger_gap_mm: 22.0     # fingertip centres along tool z (die 16 mm fits between)
  finger_thickness_mm: 4.0
  finger_width_mm: 10.0
  finger_below_tcp_mm: 2.0
  rgba: [0.55, 0.56, 0.6, 1.0]
  finger_rgba: [0.15, 0.35, 0.75, 1.0]

# The world's variation (schema: servonet.sim.variation_config). Each factor has its own switch and
# ranges ([lo, hi] drawn uniformly). Collection draws one world per trajectory (the plan's world_seed),
# evaluation one per episode (the placement's seed); a rig opened with any factor on starts in the
# world of `seed`. Each factor draws from its own generator: the same seed gives the same world.
randomize:
  seed: 0
  die:
    enabled: false
    yaw_deg: [0.0, 90.0]          # added to every placement's yaw (the five face's full symmetry)
    size_scale: [0.95, 1.05]      # edge length factor
    tint_jitter: 0.05             # body colour factor 1 +- this per channel
    pip_spacing_scale: [0.92, 1.06]
    pip_grey: [0.03, 0.25]        # pip colour (grey level)
  light:
    enabled: false
    intensity: [0.6, 1.4]         # overhead light and headlight factor
    colour_jitter: 0.1            # white balance, per channel 1 +- this, every light
    direction_deg: 40.0           # overhead light tilted up to this from nominal, any azimuth
    led_intensity: [0.7, 1.2]     # LED ring factor
    led_exponent: [1.0, 10.0]     # LED spot fall-off exponent (nominal 2)
    led_attenuation_quadratic: [0.0, 20.0]   # LED distance fall-off 1 / (1 + q d^2), 1/m^2
  table:
    enabled: false
    patterns: [checker, wood, granite, linen, blotches, flat]
    textures: 6                   # textures built with the world (from `seed`); each draw picks one
    texture_px: 1024
    texture_mm: 300.0             # table length one texture covers
    hue_deg: [0.0, 360.0]         # tint
    saturation: [0.0, 0.5]
    value: [0.15, 0.6]            # brightness (the die is white)
    specks_per_dm2: [0.0, 40.0]   # per texture
    scratches_per_dm2: [0.0, 6.0]
    shift_mm: 100.0               # the table slides (and turns freely) under the scene
  camera:
    enabled: false                # replaces camera.noise_std / blur_sigma_px when on
    blur_sigma_px: [0.0, 1.2]
    gain: [0.75, 1.3]             # exposure/gain
    noise_std: [0.5, 4.0]         # grey levels
    jpeg_quality: [60, 90]        # MJPEG quality of the USB stream
  latency:
    enabled: false
    periods: [1, 3]               # frames delivered this many camera periods late
    fps: 30.0                     # camera rate on the rig's clock (the loop keeps its own)
  mount:
    enabled: false                # the controller is not told
    tilt_deg: 2.0                 # optical axis tilted up to this, any direction
    offset_mm: 1.0                # lens offset up to this along each tool axis
  clutter:
    enabled: false
    count: [0, 2]                 # distractor objects
    distance_mm: [20.0, 70.0]     # centre distance from the die
    clearance_mm: 4.0             # gap kept between their footprints and the die's
    radius_mm: [3.0, 14.0]        # footprint radius
    height_mm: [2.0, 12.0]
    shapes: [box, cylinder, capsule, sphere]
    # colours: conf/clutter/palette.yaml (defaults list)
