# GPS (24-slot baseline, Walker approximation 55:24/6/2 at 20200 km)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: GPS
mission_type: NM
resembles: "GPS"
source_note: "GPS SPS Performance Standard: 6 planes, 24 baseline slots; Walker 55:24/6/2 approximation"
constellation: {source: walker, pattern: delta, planes: 6, sats_per_plane: 4, phasing: 2, altitude_km: 20200.0, inclination_deg: 55.0}
missions: {common_total: 4800, volume_gbit: 0.5, survival_slots: 6}
