# @package _global_
# the two changes that each end the unlearning at K = 3 (seed 0, docs/RESULTS.md), together: the paper's relay
# credit in reading (b) and the TMS's no-station reading, with today's learner (TD(0), no standardisation,
# train.envs=4)
env:
  relay_credit: store_forward
  tms_aux_when: no_station
