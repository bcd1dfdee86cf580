# ICMS: one-level multi-agent A2C; a CS chooses among downlink, ISL relays and IDL partners at once
defaults:
  # the shared A2C hyperparameters (paper values unless noted there)
  - /learner/a2c@_here_
  - _self_
name: icms
# learned (A2C) or rule (no training)
kind: learned
# the env's action structure: hierarchical, independent (no IDLs), direct (downlink or hold), flat (one level)
action_structure: flat
