# @package _global_
# advantages standardised over each stage's counted transitions of an update
algorithm:
  normalize_advantage: true
env:
  relay_credit: unconditional
  tms_aux_when: always
