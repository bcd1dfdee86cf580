# @package _global_
# Table "Different algorithms' performance under different the number of domains": total completed missions
# for K = 2..6 domains, Mode 1 and Mode 2 (with the common/burst split), every algorithm; the report sets it
# beside the paper's numbers (hicms/paper_results.py).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: scalability
  title: "Completed missions vs number of domains K"
  x: scenario.name
  x_label: scenario (K domains)
  metrics: [completed, completed_common, completed_burst, mcr]
  # one panel per mode
  panel: mode.name
hydra:
  sweeper:
    params:
      scenario: k2,k3,k4,k5,k6
      mode: common,burst
      # the paper's five algorithms and our CGR reference; glob keeps only those with a conf/algorithm file
      algorithm: glob([hicms,idms,ncms,icms,bts,cgr])
      seed: 0,1,2
