# @package _global_
# Fig. "The total number of completed missions and MCR versus E_max" (HICMS, IDMS, NCMS; common missions).
defaults:
  # the multirun, quiet logs and one logger group (conf/experiment_base/sweep.yaml)
  - /experiment_base/sweep
  - _self_
experiment:
  name: battery
  title: "Completed missions and MCR vs E_max"
  # the paper's CSs carry twice the NCSs' battery; each sweep point keeps that ratio
  x: resources.ncs_battery_kj
  x_label: "E_max of NCSs [kJ] (CSs: 2x)"
  metrics: [completed, mcr]
hydra:
  sweeper:
    params:
      algorithm: hicms,idms,ncms
      # no axis values survive in the paper's source; it fixes NCS 100 kJ / CS 200 kJ. A transmitting slot
      # costs (20 + 5) W x 100 s = 2.5 kJ and sunlight returns 2 kJ, with 75 % of E_max usable: 25 kJ lasts
      # about 7 transmitting slots in eclipse (energy binds), 200 kJ about 60 (it hardly does). Each value
      # sets both keys.
      resources: >-
        choice({ncs_battery_kj:25,cs_battery_kj:50},{ncs_battery_kj:50,cs_battery_kj:100},
        {ncs_battery_kj:75,cs_battery_kj:150},{ncs_battery_kj:100,cs_battery_kj:200},
        {ncs_battery_kj:150,cs_battery_kj:300},{ncs_battery_kj:200,cs_battery_kj:400})
      seed: 0,1,2
