# Coarse grid (thesis §6.1): 4 x 13 cells over 40 x 130 mm, Δ = 10 mm, centred on (255, 0): cells cover
# x ∈ [235, 275] (centres 240-270), y centres -60..60. The thesis centred it on (230, 0), which the real
# Meca500 cannot reach at z_a (q5 beyond its ±115° for x < ~230 at y = 0; README, Working region).
# Cell (r, c) centre: x = center_x_mm + (r - (rows-1)/2) step_mm, y = center_y_mm + (c - (cols-1)/2) step_mm.
kind: coarse
rows: 4                   # along base x
cols: 13                  # along base y
step_mm: 10.0
center_x_mm: 255.0
center_y_mm: 0.0
base_pose: [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]   # mm, deg
z_arrival_mm: 17.0        # z_a
speed_mm_s: 15.0          # MoveLin (SetCartLinVel)
log_period_s: 0.03333333333333333   # T_l = 1/30 s
eta_linear_mm_s: 0.01     # η1
eta_angular_deg_s: 0.1    # η2
