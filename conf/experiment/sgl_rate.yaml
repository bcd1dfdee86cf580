# @package _global_
# Fig. "The total number of completed missions and MCR versus SGL transmission rate" (HICMS, IDMS, NCMS;
# common missions).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: sgl_rate
  title: "Completed missions and MCR vs SGL rate"
  x: sgl.fixed_rate_mbps
  x_label: SGL rate [Mbps]
  metrics: [completed, mcr]
hydra:
  sweeper:
    params:
      algorithm: hicms,idms,ncms
      # the paper's figure has no axis values left in the source; it fixes 60 Mbps (X band, Golkar 2015): we
      # span 1/3x to 2x of it, from SGL-starved (20 Mbps = 2 Gbit per slot, two CMs) to plentiful
      sgl.fixed_rate_mbps: 20,40,60,80,100,120
      seed: 0,1,2
