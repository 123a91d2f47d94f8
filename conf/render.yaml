# servonet-render: look at the simulated world.
#   servonet-render pose=[255,0,190,0,90,0] die=[255,0,0] out=view.png
#   servonet-render die=null view=both
defaults:
  - render_schema
  - world: sim
  - paths: default
  - hydra: default
  - _self_

pose: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]   # TCP [x, y, z (mm), alpha, beta, gamma (deg)]
die: [255.0, 0.0, 0.0]                      # [x_mm, y_mm, yaw_deg] or null
out: view.png
view: endoscope                             # endoscope | scene | both
joints_seed_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
