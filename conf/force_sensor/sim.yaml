# Simulated force/torque sensor (schema: servonet.sim.config.SimForceSensorConfig).
# segments: [{t_start_s, t_end_s, force_n: [3], torque_nm: [3], ramp_s}] in the sensor frame.
defaults:
  - sim_schema
  - _self_

kind: sim
segments: []
noise_force_n: 0.0
noise_torque_nm: 0.0
bias_force_n: [0.0, 0.0, 0.0]
bias_torque_nm: [0.0, 0.0, 0.0]
seed: 0
