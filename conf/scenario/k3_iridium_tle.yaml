# K = 3 with D1 flown from real Iridium NEXT TLEs (hicms/data/tle/iridium_next.tle, 80 TLEs in catalogue
# order: 66 in 6 planes x 11 are kept, the spare and the off-shell satellites are left out); slot 0 at the TLEs'
# epoch
defaults:
  - /domain@domains.D1: d1_iridium_tle
  - /domain@domains.D2: d2
  - /domain@domains.D3: d3
  - _self_

name: k3_iridium_tle
description: "3 domains, D1 = real Iridium NEXT TLEs"
auxiliary_pairs: null
# slot 0: null = the TLEs' epoch (the latest element set's, to the minute); or an ISO 8601 date-time
epoch_utc: null
