# @package _global_
# Beyond the paper: every entity of an observation also shows the slots to its next contact with a station
# that is up now, as if a station down now stayed down (env.observation=station_state; docs/model.md,
# "Observations"): the current state of the ground network, which CGR planning on the nominal plan lacks
env:
  observation: station_state
