# @package _global_
# TorchRL's GAE (lambda 0.95) on the target critic instead of the paper's TD(0)
algorithm:
  advantage: gae
  gae_lambda: 0.95
env:
  relay_credit: unconditional
  tms_aux_when: always
