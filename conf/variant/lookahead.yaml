# @package _global_
# Beyond the paper: every entity of an observation also shows the slots to its next station contact in the
# contact plan (env.observation=lookahead; docs/model.md, "Observations")
env:
  observation: lookahead
