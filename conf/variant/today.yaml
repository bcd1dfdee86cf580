# @package _global_
# HICMS before the paper's relay credit and the no-station TMS became the defaults: the unconditional
# credit, an auxiliary domain whenever its IDL is feasible; every other variant but the references changes
# this one (its other readings written out, so that the ablation does not follow the defaults)
env:
  relay_credit: unconditional
  tms_aux_when: always
