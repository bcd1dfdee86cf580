# @package _global_
# the paper's relay credit, reading (b): a later downlink by the chosen relay pays the decision that earned it
env:
  relay_credit: store_forward
  tms_aux_when: always
