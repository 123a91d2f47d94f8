# A Bota Systems F/T sensor through bota-driver (schema: servonet.hardware.config.BotaConfig).
#   force_sensor=bota force_sensor.config_file=/path/to/sensor.json
defaults:
  - bota_schema
  - _self_

kind: bota
config_file: force_sensor/bota_dummy.json   # driver JSON (relative: under conf/, then the cwd); default = driver's dummy
tare_on_start: true
read_timeout_s: 1.0
max_frame_age_s: 0.5
poll_period_s: 0.005     # reader polls the driver (its blocking read holds the GIL)
