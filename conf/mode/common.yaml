# Mode 1: common missions only
name: common
burst:
  # burst missions on CM satellites
  enabled: false
  # share of the CM domains' missions that arrive as burst missions (Mode 2 keeps Mode 1's total)
  share: 0.0
  # or an explicit Poisson rate per CM satellite per slot; null derives it from share
  rate_per_sat_slot: null
  # with an explicit rate: false takes the burst CMs out of the domain's total (Mode 2 keeps Mode 1's total);
  # true adds them on top of the common CMs that share leaves (the burst-rate figure; docs/model.md)
  rate_on_top: false
  # initial survival of a burst mission (the paper: 3 slots)
  survival_slots: 3
  # data volume of a burst CM
  volume_gbit: 1.0
