# @package _global_
# Figs. "The number of completed missions versus the survival time slot of burst CMs" (HICMS, IDMS, NCMS and
# HICMS, ICMS, BTS), Mode 2 at its default burst share.
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - override /mode: burst
  - _self_
experiment:
  name: burst_survival
  title: "Completed common and burst missions vs burst CM survival"
  x: mode.burst.survival_slots
  x_label: burst CM survival [slots]
  metrics: [completed, completed_common, completed_burst]
  # the paper's two figures of this sweep
  plots:
    cms_gain: [hicms, idms, ncms]
    cross_domain: [hicms, icms, bts]
hydra:
  sweeper:
    params:
      algorithm: hicms,idms,ncms,icms,bts
      # the paper fixes 3 slots elsewhere and reports completions that rise, then level off; 1 (downlink
      # or one relay now) .. 9 (half a common CM's 18 slots) covers the rise and the plateau
      mode.burst.survival_slots: 1,2,3,4,6,9
      seed: 0,1,2
