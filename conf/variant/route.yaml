# @package _global_
# Beyond the paper: every entity of an observation also shows the slots to the earliest delivery of data held
# there over CGR's routes, planned without the stations down now (env.observation=route; docs/model.md,
# "Observations"): a one-hop policy that sees what a multi-hop planner knows
env:
  observation: route
