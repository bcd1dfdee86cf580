# @package _global_
# Beyond the paper: imitate_cgr_station (behaviour cloning of cgr_station for 100 episodes, with the route
# observation) and then A2C kickstarted by the same expert (docs/model.md, "Learning"): the expert's
# cross-entropy on the learner's own states stays in each actor's loss at weight 1 for all of A2C
defaults:
  - imitate_cgr_station
algorithm:
  kickstart_coef: 1.0
  kickstart_decay_episodes: 0
