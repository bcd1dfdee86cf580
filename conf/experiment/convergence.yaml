# @package _global_
# Fig. "Convergence performance of the HICMS and existing algorithms": MCR per training episode with common
# missions only (Mode 1) and with burst missions (Mode 2). Rule-based algorithms do not learn, so the learned
# ones are swept: HICMS and the existing learned schedulers IDMS and ICMS.
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: convergence
  title: "Convergence: MCR per training episode"
  x: episode
  x_label: training episode
  metrics: [mcr]
  # one panel per mode
  panel: mode.name
hydra:
  sweeper:
    params:
      algorithm: hicms,idms,icms
      mode: common,burst
      seed: 0,1,2
