# OneWeb Gen2 near-polar shell (36 planes x 49 at 1200 km, 87.9 deg: 1,764 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: ONEWEB_G2_POLAR
mission_type: CM
resembles: "OneWeb Gen2 near-polar shell"
source_note: "OneWeb's second-generation modification SAT-MPL-20210112-00007 (6,372 satellites at 1,200 km: 36 planes at 87.9 deg, 32 at 55 deg, 32 at 40 deg); planes over 180 deg as a star pattern; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: star, planes: 36, sats_per_plane: 49, phasing: 1, altitude_km: 1200.0, inclination_deg: 87.9}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 70560, volume_gbit: 1.0, survival_slots: 18}
