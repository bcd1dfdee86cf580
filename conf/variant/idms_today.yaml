# @package _global_
# IDMS as archived: the reference beside today's HICMS
defaults:
  - override /algorithm: idms
