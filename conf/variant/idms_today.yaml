# @package _global_
# IDMS under the unconditional credit: the reference beside `today`
defaults:
  - override /algorithm: idms
env:
  relay_credit: unconditional
