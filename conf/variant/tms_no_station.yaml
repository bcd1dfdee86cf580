# @package _global_
# the TMS may choose an auxiliary domain only while its CS has no station in view
env:
  relay_credit: unconditional
  tms_aux_when: no_station
