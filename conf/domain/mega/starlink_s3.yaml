# Starlink shell 3 (36 x 20 at 570 km, 70 deg)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_S3
mission_type: CM
resembles: "Starlink shell 3"
source_note: "FCC grant SAT-MOD-20200417-00037; F=1 is our choice"
constellation: {source: walker, pattern: delta, planes: 36, sats_per_plane: 20, phasing: 1, altitude_km: 570.0, inclination_deg: 70.0}
missions: {common_total: 28800, volume_gbit: 1.0, survival_slots: 18}
