# @package _global_
# ICMS as archived: the reference beside today's HICMS
defaults:
  - override /algorithm: icms
