# @package _global_
# What every experiment of conf/experiment/ shares: a Hydra multirun whose jobs log quietly and into one group.
# An experiment file takes it through its defaults list and adds its own section and sweep params.
train:
  # a sweep's log should not fill with progress bars
  progress: false
logger:
  # wandb: the sweep's runs share one group, so the comparison is one dashboard (other loggers ignore it)
  group: ${experiment.name}
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/${experiment.name}/${now:%Y-%m-%d_%H-%M-%S}
