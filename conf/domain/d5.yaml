# D5: communication domain, a near-polar 60-satellite system
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D5
mission_type: CM
resembles: "a near-polar 60-satellite LEO system (1070 km, 85 deg); no exact real match"
source_note: "delta pattern 85:60/6/1 is our choice (F=1)"
constellation:
  source: walker
  pattern: delta
  planes: 6
  sats_per_plane: 10
  phasing: 1
  altitude_km: 1070.0
  inclination_deg: 85.0
missions:
  common_total: 7200
  volume_gbit: 1.0
  survival_slots: 18
