# Kuiper 590 km shell (28 planes x 28 at 590 km, 33.0 deg: 784 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: KUIPER_590
mission_type: CM
resembles: "Kuiper 590 km shell"
source_note: "Kuiper Systems, FCC authorization FCC 20-102 (July 2020; SAT-LOA-20190704-00057): 3,236 satellites in three shells; planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 28, sats_per_plane: 28, phasing: 1, altitude_km: 590.0, inclination_deg: 33.0}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 31360, volume_gbit: 1.0, survival_slots: 18}
