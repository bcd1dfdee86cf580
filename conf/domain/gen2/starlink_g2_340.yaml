# Starlink Gen2 340 km shell (48 planes x 110 at 340 km, 53.0 deg: 5,280 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_G2_340
mission_type: CM
resembles: "Starlink Gen2 340 km shell"
source_note: "SpaceX Gen2 amendment SAT-AMD-20210818-00105, Configuration 1 (29,988 satellites in nine shells), as tabulated in the FCC's Gen2 order FCC 22-91 (December 2022); planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 48, sats_per_plane: 110, phasing: 1, altitude_km: 340.0, inclination_deg: 53.0}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 211200, volume_gbit: 1.0, survival_slots: 18}
