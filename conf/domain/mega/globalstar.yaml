# Globalstar (Walker delta 52:48/8/1 at 1414 km)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: GLOBALSTAR
mission_type: OM
resembles: "Globalstar"
source_note: "Walker delta 52:48/8/1"
constellation: {source: walker, pattern: delta, planes: 8, sats_per_plane: 6, phasing: 1, altitude_km: 1414.0, inclination_deg: 52.0}
missions: {common_total: 1824, volume_gbit: 3.0, survival_slots: 72}
