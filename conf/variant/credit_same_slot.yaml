# @package _global_
# the paper's relay credit, reading (a): a downlinking relay sends on in the same slot what it accepted
env:
  relay_credit: same_slot
  tms_aux_when: always
