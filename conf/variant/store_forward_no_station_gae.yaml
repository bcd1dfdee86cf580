# @package _global_
# the defaults (the paper's relay credit, reading (b), and the TMS's no-station reading) with TorchRL's GAE
# (lambda 0.95) instead of TD(0): GAE alone ends the unlearning under the old readings, so it is tested on top
# of the two readings without the other learner options of `combined`
env:
  relay_credit: store_forward
  tms_aux_when: no_station
algorithm:
  advantage: gae
  gae_lambda: 0.95
