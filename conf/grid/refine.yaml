# Refine grid (thesis §6.2): 10 x 10 cells, Δ = 1 mm, around the target (255, 0), start z = 40.
# Cell (r, c) centre: x = center_x_mm + (r - (rows-1)/2) step_mm, y = center_y_mm + (c - (cols-1)/2) step_mm.
kind: refine
rows: 10                  # along base x
cols: 10                  # along base y
step_mm: 1.0
center_x_mm: 255.0
center_y_mm: 0.0
base_pose: [255.0, 0.0, 40.0, 0.0, 90.0, 0.0]    # mm, deg (z = refine switch h)
z_arrival_mm: 17.0        # z_a
speed_mm_s: 5.0           # MoveLin (SetCartLinVel)
log_period_s: 0.03333333333333333   # T_l = 1/30 s
eta_linear_mm_s: 0.01     # η1
eta_angular_deg_s: 0.1    # η2
