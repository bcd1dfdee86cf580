# K = 4 with D4 flown from real GPS TLEs instead of a Walker pattern
defaults:
  - /domain@domains.D1: d1
  - /domain@domains.D2: d2
  - /domain@domains.D3: d3
  - /domain@domains.D4: d4_tle
  - _self_

name: k4_gps_tle
description: "4 domains, D4 = real GPS TLEs"
auxiliary_pairs: null
# slot 0: null = the TLEs' epoch (the latest element set's, to the minute); or an ISO 8601 date-time
epoch_utc: null
