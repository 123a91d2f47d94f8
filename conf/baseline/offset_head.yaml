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
