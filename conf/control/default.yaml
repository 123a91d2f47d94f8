# The servo loop (schema: servonet.control.config.ControlConfig). Units in the key names.
# Thesis values: dt, z_a, h, eta, lambda, alpha (§4.3-4.5, §6.2), admittance (ch. 5, §6.3.4).
defaults:
  - default_schema
  - /detect@image_yaw.detect: die   # the one set of die-detector thresholds (conf/detect/die.yaml)
  - _self_

dt_s: 0.05               # loop period on the rig's clock
arrival_z_mm: 17.0       # z_a: zero velocity and done at TCP z <= z_a
success_threshold_mm: 1.0 # reached = stopped at z_a with the TCP-die xy error <= this (servo and evaluation)
success_yaw_threshold_deg: null # with a number, reached also needs the final yaw error (fingers vs die faces, mod 90) <= this (deg)
eta_linear: 0.01         # renormalize thresholds on the network output (eta_1, eta_2)
eta_angular: 0.1
presence_threshold: 0.25 # ||raw linear output|| below this -> zero twist: no target, no motion (ch. 7, blank frames)
presence_from_policy: true # a policy's own gate, measured on its data at export, replaces the line above
presence_release_fraction: 0.5 # hysteresis: once moving, keep moving while ||output|| >= this x the gate, and at least
                               # the policy's blank max (1: the thesis's plain gate; issue 11: an over-exposed die sags under it)
dls: true                # false: plain inverse J^-1 (the §6.3.3 comparison)
# DLS lambda, dimensionless: it damps the unit-consistent Jacobian (linear rows / length_scale_mm),
# whose singular values are rad-like; joint-rate gain <= 1/(2*lambda) ~ 16.7 rad/s per scaled twist unit.
damping: 0.03
length_scale_mm: 100.0   # characteristic length L of the unit-consistent Jacobian
ema_alpha: 0.5           # EMA on joint rates, applied after saturation (eq. 4.10)
hold_orientation_gain_per_s: 5.0 # a turning policy's x, y rotations held to the first tick's, from FK (1/s)
vel_timeout_periods: 2.5 # SetVelTimeout = vel_timeout_periods x dt_s at the start of every run (0.125 s at 0.05 s)
max_steps: 3000
max_duration_s: 150.0    # rig clock
ort_threads: 1           # onnxruntime intra-op threads per policy
mount_correction: null   # servonet-calibrate's JSON: frames shifted by it before the networks (after every (re)mount)

gains:                   # speed of a unit network direction
  coarse: {linear_mm_s: 15.0, angular_deg_s: 2.0}   # coarse data was collected at 15 mm/s
  refine: {linear_mm_s: 5.0, angular_deg_s: 1.0}    # refine data at 5 mm/s

offset:                  # the offset head's proportional law (policy.json head=offset; direction policies use gains)
  gain_per_s: 2.0        # K: v = K * (offset - aim), the offset decays as exp(-K t) below the caps
  angular_gain_per_s: 3.0 # yaw about base z (policies trained with rotation only; x, y turns held): 0 holds it
  max_linear_mm_s: 80.0  # speed cap far from the target (the supervisor's joint limits hold too)
  max_angular_deg_s: 30.0 # yaw rate cap, deg/s
  min_linear_mm_s: 0.0   # speed floor (0: none): the last floor/K mm at this constant speed, direction kept
  aim_below_mm: 0.5      # aim under z_a so the exponential crosses it in finite time (< safety.z_floor_margin_mm)
  presence_fraction: 0.5 # zero twist while the predicted descent < this x the FK height above z_a (blank table)
  presence_above_mm: 5.0 #   only that high above z_a
  z_source: network      # the vertical offset: network (the predicted dz) | fk (exact height above z_a)
image_yaw:               # the yaw from the die's edges in the frame (ours, issue 12; servonet.control.image_yaw)
  enabled: false         # true: turn the fingers to the die's faces (refused with a policy trained with rotation)
  gain_per_s: 4.0        # K: the yaw error decays as exp(-K t) below the cap
  max_deg_s: 45.0        # yaw rate cap (J4 at <= 0.71 of its limit from the start poses; 60: 0.92)
  goal_angle_deg: 0.0    # the die's edge angle in the frame with the fingers parallel to its faces (image axes = tool's)
  min_area_px: 400.0     # a smaller die blob's angle does not count (px^2; ~2200 from the highest start)
  hysteresis_deg: 5.0    # the committed yaw may stay this far past +-45 deg from the working orientation
image_xy:                # the last mm's lateral offset from the die's image (ours, issue 12; servonet.control.image_xy)
  enabled: false         # true: below below_mm the proportional law drives on it (the policy's reference view)
  below_mm: 22.0         # height above z_a, mm: from the hand-over (h = 40) on; the reference view reaches it (0-22)
  max_offset_mm: 16.0    # a blob implying more does not count (hand-overs: p95 ~10, max ~16 mm in the varied world)
  min_fill: 0.7          # nor one filling less of its min-area rectangle (the die 0.8-0.99 off the border)
  min_aspect: 0.9        # nor an oblong one (short / long side; the die 0.96-1)
  max_circularity: 0.85  # nor a round one (4 pi area / perimeter^2: a disc ~0.9, the die <= 0.79)
  area_ratio: [0.8, 1.5] # nor one whose area over the reference's at that height is outside (the die 0.87-1.36)
  hold_s: 0.3            # a frame whose detection does not count keeps the last that did, this long after it was taken
# A direction network's speed: gains (the thesis: its unit direction at the constant gains above) |
# fk_height (issue 12: the offset left along its direction from FK's height above z_a, u * h / -u_z,
# driven by the offset law above: fast far away, exponential near, no EMA)
direction_law: gains
direction_min_descent: 0.3 # fk_height applies where the unit direction descends at least this (-u_z), else gains

switching:               # coarse while z > h, refine once z <= h; back to coarse above h + hysteresis
  refine_below_mm: 40.0
  hysteresis_mm: 5.0
  rise_after_push_to_mm: null # a push ending at z <= h: rise straight up to this z (> h + hysteresis) first; null: no rise (thesis)
  rise_speed_mm_s: 30.0

safety:                  # MoveIt Servo's rules (servonet.control.safety)
  speed_limit_fraction: 1.0   # uniform scale to this fraction of the Table 3.1 speeds (direction kept)
  joint_margin_deg: 0.25      # no motion further toward a range end inside this margin
  halt_all_on_joint_limit: true
  kappa_decelerate: 60.0      # condition number (unit-consistent J, damped as the inverse sees it)
  kappa_hard_stop: 200.0      #   linear slow-down between the two, zero beyond; only when approaching
  stale_frame_periods: 4.0    # frame older than 4 dt -> zero command (a USB endoscope streams 33-133 ms late)
  z_floor_margin_mm: 3.0      # never below z_a - 3 mm (now or one tick ahead)

admittance:              # SI inside; converted to mm/s and deg/s once
  enabled: true
  mass: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]              # kg, kg m^2
  damping: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]  # N s/m, N m s/rad: v_ss = F / D
  force_eps_n: 0.5       # per-axis gates f_eps, tau_eps
  torque_eps_nm: 0.5
  velocity_deadband: 1.0e-4   # v_eps, m/s and rad/s
  switch_force_n: 1.0    # f_S: engaged while ||f_bar|| > f_S
  switch_torque_nm: null # tau_S (thesis future work); null = torque does not switch
  max_linear_mm_s: 30.0
  max_angular_deg_s: 15.0
  sensor_to_ee: [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]   # thesis R
  handback_ramp_s: 0.25  # CNN twist blended in over this time after a push
