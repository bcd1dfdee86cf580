# D6: observation domain resembling Globalstar
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D6
mission_type: OM
resembles: "Globalstar: Walker delta 52:48/8/1 at 1414 km"
source_note: "Globalstar's first-generation constellation is the Walker delta 52:48/8/1 (Walker constellation literature)"
constellation:
  source: walker
  pattern: delta
  planes: 8
  sats_per_plane: 6
  phasing: 1
  altitude_km: 1414.0
  inclination_deg: 52.0
missions:
  common_total: 1824
  volume_gbit: 3.0
  survival_slots: 72
