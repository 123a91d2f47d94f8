# Simulated Meca500 cell (schema: servonet.sim.config.WorldConfig).
defaults:
  - sim_schema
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

randomize:
  enabled: false          # rig randomizes the world on open when true
  seed: 0
  light_intensity: [0.7, 1.2]
  light_color_jitter: 0.08
  table_tint_jitter: 0.15
  table_texrepeat_scale: [0.7, 1.4]
  die_tint_jitter: 0.06
