# @package _global_
# every change at once: relay credit reading (b), the TMS's no-station reading, GAE, standardised advantages,
# the paper's cadence
env:
  relay_credit: store_forward
  tms_aux_when: no_station
algorithm:
  advantage: gae
  gae_lambda: 0.95
  normalize_advantage: true
train:
  envs: 1
