# @package _global_
# IDMS under the paper's relay credit, reading (b), with GAE (lambda 0.95), as HICMS in
# store_forward_no_station_gae
defaults:
  - override /algorithm: idms
env:
  relay_credit: store_forward
algorithm:
  advantage: gae
  gae_lambda: 0.95
