# Simulated endoscope (schema: servonet.sim.config.SimCameraConfig); geometry lives in world/sim.yaml.
defaults:
  - sim_schema
  - _self_

kind: sim
noise_std: 0.0        # Gaussian sensor noise, grey levels (0-255)
blur_sigma_px: 0.0    # Gaussian blur sigma, px
seed: 0
exposure_s: 0.0       # exposure blur: the frame integrates the motion over this, s (0 = instantaneous;
                      #   a USB endoscope under its LEDs: ~0.0167, up to one frame period 0.033)
exposure_samples: 8   # renders averaged over the exposure (each ~3-6 ms)
