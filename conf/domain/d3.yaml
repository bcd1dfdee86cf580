# D3: navigation domain resembling GLONASS
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D3
mission_type: NM
resembles: "GLONASS: Walker delta 64.8:24/3/1 at 19100 km"
source_note: "GLONASS's nominal 24-slot constellation is the Walker delta 64.8:24/3/1 (GLONASS ICD, slot layout)"
constellation:
  source: walker
  pattern: delta
  planes: 3
  sats_per_plane: 8
  phasing: 1
  altitude_km: 19100.0
  inclination_deg: 64.8
missions:
  common_total: 4800
  volume_gbit: 0.5
  survival_slots: 6
