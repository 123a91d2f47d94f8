# Kinematic Meca500 (schema: servonet.sim.config.SimRobotConfig).
defaults:
  - sim_schema
  - _self_

kind: sim
joint_accel_deg_s2: [600.0, 600.0, 720.0, 1200.0, 1200.0, 2000.0]
joint_limit_margin_deg: 0.5     # velocity mode halts this far before a joint range limit
vel_timeout_s: 0.05             # SetVelTimeout at activation, the Meca500's default (servo runs set their own)
joint_vel_limit_percent: 100.0  # SetJointVelLimit at start, % of Table 3.1 speeds
cart_lin_vel_mm_s: 50.0         # SetCartLinVel at start
cart_lin_acc_mm_s2: 200.0       # MoveLin linear acceleration ramps
cart_ang_vel_deg_s: 45.0
cart_ang_acc_deg_s2: 180.0
move_lin_ik_period_s: 0.05      # queued moves evaluated at reads/renders and at least this often (0 = every substep)
rate_difference_s: 0.001        # central difference giving a queued move's joint rates (GetRtCartVel), s
encoder_noise_deg: 0.0          # std of Gaussian noise on joint reads
seed: 0
start_activated: true           # starts activated and homed
initial_joints_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
