# Galileo (Walker delta 56:24/3/1 at 23222 km)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: GALILEO
mission_type: NM
resembles: "Galileo"
source_note: "Galileo OS SIS ICD: Walker 56:24/3/1, semi-major axis 29600 km"
constellation: {source: walker, pattern: delta, planes: 3, sats_per_plane: 8, phasing: 1, altitude_km: 23222.0, inclination_deg: 56.0}
missions: {common_total: 4800, volume_gbit: 0.5, survival_slots: 6}
