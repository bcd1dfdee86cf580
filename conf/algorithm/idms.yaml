# IDMS: BMS-only multi-agent A2C without IDLs: every domain schedules on its own
defaults:
  # the shared A2C hyperparameters (paper values unless noted there)
  - /learner/a2c@_here_
  - _self_
name: idms
# learned (A2C) or rule (no training)
kind: learned
# the env's action structure: hierarchical, independent (no IDLs), direct (downlink or hold), flat (one level)
action_structure: independent
