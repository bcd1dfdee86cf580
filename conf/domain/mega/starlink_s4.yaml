# Starlink polar shell (6 x 58 at 560 km, 97.6 deg)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_S4
mission_type: CM
resembles: "Starlink polar shell"
source_note: "FCC grant SAT-MOD-20200417-00037; planes spread over 360 deg; F=1 is our choice"
constellation: {source: walker, pattern: delta, planes: 6, sats_per_plane: 58, phasing: 1, altitude_km: 560.0, inclination_deg: 97.6}
missions: {common_total: 13920, volume_gbit: 1.0, survival_slots: 18}
