# @package _global_
# ICMS under the paper's relay credit, reading (b), as HICMS in credit_store_forward
defaults:
  - override /algorithm: icms
env:
  relay_credit: store_forward
