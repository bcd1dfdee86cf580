# @package _global_
# Beyond the paper: a learner (algorithm=icms, hicms or idms) that starts from cgr_station's choices,
# behaviour cloning for 100 episodes before A2C (algorithm.imitate; docs/model.md, "Learning"), with the route
# observation, in which the expert's choice is visible (every entity shows the slots to the earliest delivery
# of data held there over cgr_station's routes)
algorithm:
  imitate: cgr_station
  imitation_episodes: 100
  imitation_epochs: 20
env:
  observation: route
