# Mode 2: common and burst missions; a share of each CM domain's missions arrives as burst CMs
name: burst
burst:
  enabled: true
  # 30 % of CMs arrive as bursts: the paper does not state its split; see docs/model.md
  share: 0.3
  rate_per_sat_slot: null
  rate_on_top: false
  survival_slots: 3
  volume_gbit: 1.0
