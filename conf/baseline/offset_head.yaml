# @package baselines.offset_head
# A pair trained with the offset head (model.head=offset) beside the root policy's direction pair:
#   servonet-evaluate policy.coarse=DIR policy.refine=DIR 'baseline=[two_network,two_network_fk,offset_head,ibvs]'
#     baselines.offset_head.policy.coarse=DIR baselines.offset_head.policy.refine=DIR
# under the fast law's settings (two_network_fk's control: the offset law's K, floor, aim, 30 fps, the
# rise after a push). A role left unset would drive the root's policy: refused at load (head: offset).
defaults:
  - two_network_fk@_here_
  - _self_
kind: two_network
label: offset head
head: offset
control:
  offset:                    # its presence rule (control.offset), looser than the fast law's: an offset net's
    presence_fraction: 0.25  # predicted descent runs short near the top (at 0.5: 2 of 50 held at z = 114, 183 mm)
    presence_above_mm: 10.0  # and near z_a (down to 5 mm: 9 of 50 held ~5 mm above z_a; README)
