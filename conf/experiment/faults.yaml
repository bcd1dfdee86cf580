# @package _global_
# Beyond the paper: completed missions and MCR vs fault intensity (docs/model.md, "Faults"): the heavy preset's
# onset rates scaled from 0 (the fault-free network, the scalability table's K = 3 jobs) to 1 (heavy), K = 3,
# both modes, every algorithm and CGR; each learned algorithm trains under the faults it is evaluated on (the
# faults of an episode come from its seed, so every algorithm meets the same faults on the same draws).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - override /faults: heavy
  - _self_
experiment:
  name: faults
  title: "Completed missions and MCR vs fault intensity (K = 3)"
  x: faults.intensity
  x_label: fault intensity (x heavy)
  metrics: [completed, completed_common, completed_burst, mcr]
  # one panel per mode
  panel: mode.name
hydra:
  sweeper:
    params:
      scenario: k3
      mode: common,burst
      faults.intensity: 0,0.25,0.5,0.75,1
      # the paper's five algorithms and our CGR reference; glob keeps only those with a conf/algorithm file
      algorithm: glob([hicms,idms,ncms,icms,bts,cgr])
      seed: 0,1,2
