# A USB endoscope or a network stream through OpenCV (schema: servonet.hardware.config.UsbCameraConfig).
#   camera=usb camera.source=0
#   camera=usb camera.source=http://127.0.0.1:8081/stream.mjpg    # servonet-twin's endoscope
defaults:
  - usb_schema
  - _self_

kind: usb
source: "0"              # device index, or a URL / video file OpenCV opens
width: 640
height: 480
fps: 30.0
read_timeout_s: 5.0      # read() waits this long for the first frame
reconnect_delay_s: 0.5   # reopen attempts after the stream drops
max_frame_age_s: 2.0     # read() raises when the newest frame is older (dead camera)
stream_timeout_s: 3.0    # FFmpeg open/read timeout of network streams
