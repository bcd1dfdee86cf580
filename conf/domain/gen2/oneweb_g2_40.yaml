# OneWeb Gen2 40 deg shell (32 planes x 72 at 1200 km, 40.0 deg: 2,304 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: ONEWEB_G2_40
mission_type: CM
resembles: "OneWeb Gen2 40 deg shell"
source_note: "OneWeb's second-generation modification SAT-MPL-20210112-00007 (6,372 satellites at 1,200 km: 36 planes at 87.9 deg, 32 at 55 deg, 32 at 40 deg); planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 32, sats_per_plane: 72, phasing: 1, altitude_km: 1200.0, inclination_deg: 40.0}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 92160, volume_gbit: 1.0, survival_slots: 18}
