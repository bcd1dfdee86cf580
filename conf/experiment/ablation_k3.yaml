# @package _global_
# Beyond the paper: why HICMS unlearns at K = 3 (training MCR peaks and decays; docs/model.md, "State,
# actions and rewards" and "Learning"). Each sweep point is a named variant (conf/variant/*.yaml): today's
# HICMS, each change alone (the paper's relay credit in its two readings, the TMS's no-station reading, GAE,
# standardised advantages, the paper's update cadence), all of them combined, the two that end the
# unlearning together, ICMS and IDMS today and under the paper's relay credit (reading b), and the
# defaults with GAE for HICMS and ICMS. Training curves are the x axis, so the report draws every
# variant's MCR per episode and tabulates its last 10 % of training and its evaluation.
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: ablation_k3
  title: "Ablation at K = 3: training MCR per episode"
  x: episode
  x_label: training episode
  metrics: [completed, completed_common, completed_burst, mcr]
  # one panel per mode
  panel: mode.name
hydra:
  sweeper:
    params:
      scenario: k3
      mode: common,burst
      # a variant sets the keys it changes, the algorithm too where it is not HICMS (conf/variant)
      +variant: today,credit_same_slot,credit_store_forward,tms_no_station,gae,normalized,paper_cadence,combined,store_forward_no_station,icms_today,idms_today,icms_credit_store_forward,idms_credit_store_forward,store_forward_no_station_gae,icms_credit_store_forward_gae
      seed: 0,1,2
