# D4 from real GPS TLEs (hicms/data/tle/gps.tle, 6 planes x 4), propagated with sgp4; planes and sizes given,
# so a file that no longer holds them is an error
defaults:
  - /domain_base/domain@_here_
  - _self_

name: D4
mission_type: NM
resembles: "GPS, real TLEs"
source_note: "see hicms/data/tle/README.md"
constellation:
  source: tle
  # relative paths are looked up in the working directory, then in hicms/data
  tle_file: tle/gps.tle
  # the +Grid: null = detected (conf/domain_base/domain.yaml explains each key)
  planes: 6
  sats_per_plane: 4
  pattern: null
missions:
  common_total: 4800
  volume_gbit: 0.5
  survival_slots: 6
