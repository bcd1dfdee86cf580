# OneWeb phase 1 (18 near-polar planes x 36 at 1200 km, 87.9 deg)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: ONEWEB
mission_type: CM
resembles: "OneWeb phase 1"
source_note: "OneWeb FCC filing SAT-LOI-20160428-00041 (648 satellites, 18 planes, 1200 km, 87.9 deg); planes over 180 deg as a star pattern; F=1 our choice"
constellation: {source: walker, pattern: star, planes: 18, sats_per_plane: 36, phasing: 1, altitude_km: 1200.0, inclination_deg: 87.9}
missions: {common_total: 25920, volume_gbit: 1.0, survival_slots: 18}
