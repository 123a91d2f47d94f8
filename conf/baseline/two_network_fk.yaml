# @package baselines.two_network_fk
# Fast and aligned (issue 12): the direction pair at the offset law's speed, the fingers turned to the
# die's faces from its image and, from the hand-over on, the lateral offset read from the image too
# (control.image_xy: the refine policy's reference view), beside the thesis law and IBVS in one evaluation, each under its own
# control: baseline=[two_network,two_network_fk,ibvs] (the root control drives the other two).
# The law tuned on 30 unseen nominal placements (README).
kind: two_network
label: two-network fk_height image-yaw image-xy
control:
  image_yaw:
    enabled: true          # the yaw from the die's edges in the frame (control.image_yaw)
  image_xy:
    enabled: true          # the last 16 mm's lateral offset from the die's image (control.image_xy)
  dt_s: 0.0333333          # the loop at the camera's 30 fps
  direction_law: fk_height # the offset left along the network's line from FK's height (control.direction_law)
  offset:
    gain_per_s: 5.0        # K
    aim_below_mm: 0.01     # the floor crosses z_a; the aim then only keeps the last lateral correction
    min_linear_mm_s: 20.0  # the last floor/K = 4 mm at 20 mm/s
  switching:
    rise_after_push_to_mm: 90.0 # this law is at the refine height ~1.5 s in: a push there (scenario=push) is
                                # followed by a rise into the coarse net's view (6/6 with, 0/6 without; README)
