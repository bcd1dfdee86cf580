# Iridium (Walker star 86.4:66/6/2 at 780 km)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: IRIDIUM
mission_type: CM
resembles: "Iridium"
source_note: "Walker star 86.4:66/6/2"
constellation: {source: walker, pattern: star, planes: 6, sats_per_plane: 11, phasing: 2, altitude_km: 780.0, inclination_deg: 86.4}
missions: {common_total: 10560, volume_gbit: 1.0, survival_slots: 18}
