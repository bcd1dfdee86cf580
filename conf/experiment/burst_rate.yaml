# @package _global_
# Figs. "The number of completed missions versus the arrival rate of burst CMs": the paper draws this sweep
# twice, for HICMS, IDMS, NCMS (gain of cross-domain scheduling) and for HICMS, ICMS, BTS (cross-domain
# algorithms).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - override /mode: burst
  - _self_
experiment:
  name: burst_rate
  title: "Completed common and burst missions vs burst CM arrival rate"
  x: mode.burst.rate_per_sat_slot
  x_label: burst CM arrival rate [missions per CM satellite per slot]
  metrics: [completed, completed_common, completed_burst]
  # the paper's two figures of this sweep
  plots:
    cms_gain: [hicms, idms, ncms]
    cross_domain: [hicms, icms, bts]
mode:
  burst:
    # burst CMs come on top of the common CMs (70 % of Mode 1's, as in Mode 2), so the total grows with the
    # rate as the paper's totals do, and the sweep meets the Mode 2 default at 0.222 (docs/model.md)
    rate_on_top: true
hydra:
  sweeper:
    params:
      algorithm: hicms,idms,ncms,icms,bts
      # the paper gives no rates; D1's CMs arrive at 10560 / (66 x 216) = 0.74 per satellite and slot, and
      # Mode 2's 30 % of them are 0.222. 0.05 (713 burst CMs on the 7392 common ones) .. 0.5 (7128 on 7392,
      # 1.37 x D1's Mode 1 load), with the Mode 2 default inside the range
      mode.burst.rate_per_sat_slot: 0.05,0.1,0.2,0.3,0.4,0.5
      seed: 0,1,2
