# servonet-twin: the simulated Meca500 behind the real TCP protocol, in real time.
#   servonet-twin port=10000                      # mecademicpy: robot.Connect("127.0.0.1:10000")
#   servonet-twin port=10100 firmware_version=8.4.4   # 8.4.x: real-time data on monitor_port (10001)
#   servonet-twin mjpeg_port=8081 die=[255,20,30]  # endoscope: cv2.VideoCapture("http://127.0.0.1:8081/stream.mjpg")
defaults:
  - twin_schema
  - world: sim
  - robot: sim
  - camera: sim
  - paths: default
  - workspace: default  # checked before anything moves (servonet.workspace)
  - hydra: default
  - _self_

host: 127.0.0.1
port: 10000                  # control port (0: pick a free one)
monitor_port: 10001          # only for firmware < 9 (mecademicpy hard-codes 10001)
firmware_version: 9.3.0      # advertised; sets mecademicpy's feature flags
serial: M500-TWIN-0001
monitoring_interval_s: 0.015 # cyclic real-time stream period, s
mjpeg_port: 8081             # endoscope MJPEG stream (null: none, 0: free port)
mjpeg_fps: 30.0
jpeg_quality: 90
die: [255.0, 0.0, 0.0]       # [x_mm, y_mm, yaw_deg] or null
arrival_z_mm: 17.0           # the clients' z_a: the die must be reachable at this height
arrival_orientation_deg: [0.0, 90.0, 0.0]
duration_s: null             # null: serve until Ctrl-C / SIGTERM
