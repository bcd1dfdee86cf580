# D1 from real Iridium NEXT TLEs (hicms/data/tle/iridium_next.tle as CelesTrak serves it), propagated with sgp4
name: D1
mission_type: CM
resembles: "Iridium NEXT, real TLEs"
source_note: "see hicms/data/tle/README.md"
constellation:
  source: tle
  tle_file: tle/iridium_next.tle
  # the +Grid: null = detected (conf/domain/tle_template.yaml explains each key)
  planes: null
  sats_per_plane: null
  pattern: null
  shell_tolerance_km: 10.0
  shell_tolerance_deg: 3.0
  stale_days: 14.0
  max_age_days: 365.0
missions:
  common_total: 10560
  volume_gbit: 1.0
  survival_slots: 18
