# Kuiper 610 km shell (36 planes x 36 at 610 km, 42.0 deg: 1,296 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: KUIPER_610
mission_type: CM
resembles: "Kuiper 610 km shell"
source_note: "Kuiper Systems, FCC authorization FCC 20-102 (July 2020; SAT-LOA-20190704-00057): 3,236 satellites in three shells; planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 36, sats_per_plane: 36, phasing: 1, altitude_km: 610.0, inclination_deg: 42.0}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 51840, volume_gbit: 1.0, survival_slots: 18}
