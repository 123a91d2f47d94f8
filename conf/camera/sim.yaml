# Simulated endoscope (schema: servonet.sim.config.SimCameraConfig); geometry lives in world/sim.yaml.
defaults:
  - sim_schema
  - _self_

kind: sim
noise_std: 0.0        # Gaussian sensor noise, grey levels (0-255)
blur_sigma_px: 0.0    # Gaussian blur sigma, px
seed: 0
