# Starlink shell 2 (72 x 22 at 540 km, 53.2 deg)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_S2
mission_type: CM
resembles: "Starlink shell 2"
source_note: "FCC grant SAT-MOD-20200417-00037; F=1 is our choice"
constellation: {source: walker, pattern: delta, planes: 72, sats_per_plane: 22, phasing: 1, altitude_km: 540.0, inclination_deg: 53.2}
missions: {common_total: 63360, volume_gbit: 1.0, survival_slots: 18}
