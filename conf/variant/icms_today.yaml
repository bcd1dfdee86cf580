# @package _global_
# ICMS under the unconditional credit: the reference beside `today`
defaults:
  - override /algorithm: icms
env:
  relay_credit: unconditional
