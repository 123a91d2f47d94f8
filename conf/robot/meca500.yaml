# The Meca500 through mecademicpy (schema: servonet.hardware.config.Meca500Config).
#   robot=meca500 robot.address=192.168.0.100
#   robot=meca500 robot.address=127.0.0.1:10000 robot.confirm_target_placement=false   # the protocol twin
defaults:
  - meca500_schema
  - _self_

kind: meca500
address: 192.168.0.100         # IP, or IP:PORT for a custom control port (servonet-twin)
connect_timeout_s: 5.0
activate_timeout_s: 30.0
home_timeout_s: 40.0
command_timeout_s: 5.0         # every synchronous request (GetRt*, waits)
vel_timeout_s: null            # SetVelTimeout after activation (null: the controller's 0.05 s); servo runs set
                               # control.vel_timeout_periods x control.dt_s at their start (the loop's watchdog)
joint_vel_limit_percent: 100.0 # SetJointVelLimit after every activation (firmware >= 9.3)
cart_lin_vel_mm_s: 150.0       # SetCartLinVel after every activation
synchronous_reads: true        # GetRt* ask the robot (one round trip) instead of the cached cycle
handle_sigint: true            # Ctrl-C: zero velocity + PauseMotion before the interrupt propagates
confirm_target_placement: true # place_target waits for Enter on stdin (false: log only)
target_snapshot_dir: ${paths.root_dir}/operator  # place_target saves the live view here (PNG)
