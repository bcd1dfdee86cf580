# D4: navigation domain resembling GPS
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D4
mission_type: NM
resembles: "GPS: 6 planes of 4 at 20200 km, 55 deg"
source_note: "the real GPS slots are not a Walker pattern; Walker delta 55:24/6/2 is our documented approximation (F=2 spreads the 4 slots of adjacent planes by 30 deg). Real GPS TLEs: scenario with domain d4_tle"
constellation:
  source: walker
  pattern: delta
  planes: 6
  sats_per_plane: 4
  phasing: 2
  altitude_km: 20200.0
  inclination_deg: 55.0
missions:
  common_total: 4800
  volume_gbit: 0.5
  survival_slots: 6
