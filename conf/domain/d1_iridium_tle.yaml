# D1 from real Iridium NEXT TLEs (hicms/data/tle/iridium_next.tle as CelesTrak serves it), propagated with sgp4
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D1
mission_type: CM
resembles: "Iridium NEXT, real TLEs"
source_note: "see hicms/data/tle/README.md"
constellation:
  source: tle
  tle_file: tle/iridium_next.tle
  # the +Grid: null = detected (conf/domain_base/domain.yaml explains each key)
  planes: null
  sats_per_plane: null
  pattern: null
missions:
  common_total: 10560
  volume_gbit: 1.0
  survival_slots: 18
