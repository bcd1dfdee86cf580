# D2: observation domain on the TOPEX/Jason orbit
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D2
mission_type: OM
resembles: "TOPEX/Poseidon-Jason orbit (1336 km, 66 deg); no real 48-satellite system flies it"
source_note: "delta pattern 66:48/8/1 is our choice: F=1 is the smallest phasing that staggers adjacent planes"
constellation:
  source: walker
  pattern: delta
  planes: 8
  sats_per_plane: 6
  phasing: 1
  altitude_km: 1336.0
  inclination_deg: 66.0
missions:
  common_total: 1824
  volume_gbit: 3.0
  survival_slots: 72
