# Starlink Gen2 360 km polar shell (30 planes x 120 at 360 km, 96.9 deg: 3,600 satellites)
defaults:
  - /domain_base/domain@_here_
  - _self_

name: STARLINK_G2_360
mission_type: CM
resembles: "Starlink Gen2 360 km polar shell"
source_note: "SpaceX Gen2 amendment SAT-AMD-20210818-00105, Configuration 1 (29,988 satellites in nine shells), as tabulated in the FCC's Gen2 order FCC 22-91 (December 2022); planes spread over 360 deg; phasing F=1 is our choice (the filings give none)"
constellation: {source: walker, pattern: delta, planes: 30, sats_per_plane: 120, phasing: 1, altitude_km: 360.0, inclination_deg: 96.9}
# 40 missions per satellite per 6 h, as in scenario=mega
missions: {common_total: 144000, volume_gbit: 1.0, survival_slots: 18}
