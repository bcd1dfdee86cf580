# HICMS: hierarchical multi-agent A2C; CSs decide TMS (which domain) then BMS (which link), NCSs BMS only
defaults:
  # the shared A2C hyperparameters (paper values unless noted there)
  - /learner/a2c@_here_
  - _self_
name: hicms
# learned (A2C) or rule (no training)
kind: learned
# the env's action structure: hierarchical, independent (no IDLs), direct (downlink or hold), flat (one level)
action_structure: hierarchical
