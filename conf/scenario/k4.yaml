# K = 4 domains: the paper's scalability table adds D4, D5, D6 to the main scenario {D1, D2, D3}
defaults:
  - /domain@domains.D1: d1
  - /domain@domains.D2: d2
  - /domain@domains.D3: d3
  - /domain@domains.D4: d4
  - _self_

name: k4
description: "4 domains (D1..D4)"
# explicit [[A, B], ...] auxiliary pairs; null = all others for K <= 3, a ring in config order for K > 3
auxiliary_pairs: null
# slot 0: null = time.epoch_utc (a scenario flying TLE files: their epoch); or an ISO 8601 date-time
epoch_utc: null
