# Kuiper 630 km shell (34 planes x 34 at 630 km, 51.9 deg: 1,156 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: KUIPER_630
mission_type: CM
resembles: "Kuiper 630 km shell"
source_note: "Kuiper Systems, FCC authorization FCC 20-102 (July 2020; SAT-LOA-20190704-00057): 3,236 satellites in three shells; planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 34, sats_per_plane: 34, phasing: 1, altitude_km: 630.0, inclination_deg: 51.9}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 46240, volume_gbit: 1.0, survival_slots: 18}
