# @package baselines.offset_head
# A pair trained with the offset head (model.head=offset) beside the root policy's direction pair:
#   servonet-evaluate policy.coarse=DIR policy.refine=DIR 'baseline=[two_network,offset_head,ibvs]'
#     baselines.offset_head.policy.coarse=DIR baselines.offset_head.policy.refine=DIR
# (the law follows each network's head; control.offset holds its settings). A role left unset
# would drive the root's policy: refused at load unless it has the offset head too.
kind: two_network
label: offset head
head: offset
