# @package _global_
# IDMS under the paper's relay credit, reading (b), as HICMS in credit_store_forward
defaults:
  - override /algorithm: idms
env:
  relay_credit: store_forward
