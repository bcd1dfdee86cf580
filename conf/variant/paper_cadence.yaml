# @package _global_
# Algorithm 1's cadence: one scenario at a time, an update every 72 slots (1500 updates in 500 episodes)
train:
  envs: 1
env:
  relay_credit: unconditional
  tms_aux_when: always
