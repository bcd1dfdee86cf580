# Starlink shell 1 (FCC SAT-MOD-20200417-00037: 72 planes x 22 at 550 km, 53 deg)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_S1
mission_type: CM
resembles: "Starlink shell 1"
source_note: "FCC grant SAT-MOD-20200417-00037 (April 2021); phasing F is not in the filing: F=1 is our choice"
constellation: {source: walker, pattern: delta, planes: 72, sats_per_plane: 22, phasing: 1, altitude_km: 550.0, inclination_deg: 53.0}
# 40 missions per satellite per 6 h (a lighter load than the paper's domains, to keep the mega episode tractable)
missions: {common_total: 63360, volume_gbit: 1.0, survival_slots: 18}
