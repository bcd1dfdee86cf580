# @package _global_
# Fig. "The total number of completed missions and the proportion of CMs offloaded in D2 under different the
# number of CMs" (HICMS, ICMS, BTS; common missions).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: cm_count
  title: "Completed missions and the CM share of D2's offloads vs number of CMs"
  x: scenario.domains.D1.missions.common_total
  x_label: CMs per cycle (D1)
  metrics: [completed, per_domain.D2.cm_share_of_delivered]
hydra:
  sweeper:
    params:
      algorithm: hicms,icms,bts
      # the paper's table gives 10560 CMs and the figure no values; 0.5x .. 2x of it runs from a D1 that copes
      # alone to one that needs D2's help
      scenario.domains.D1.missions.common_total: 5280,7920,10560,13200,15840,21120
      seed: 0,1,2
