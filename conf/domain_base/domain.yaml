# What a domain file of conf/domain/ may leave out: the values its optional keys take there
# (hicms.config.DomainConfig, ConstellationConfig). A domain file takes them through its defaults list
#   defaults:
#     - /domain_base/domain@_here_
#     - _self_
# and sets its own after them.
# what the domain resembles and where its numbers come from (shown in the logs and the export; no result reads them)
resembles: ""
source_note: ""
constellation:
  # walker (a Walker pattern) or tle (a TLE file, organised into a +Grid: docs/own_constellation.md)
  source: walker
  # the +Grid: a Walker pattern gives both; null for a TLE file = detected (planes from the RAAN gaps,
  # satellites per plane = the smallest plane's)
  planes: null
  sats_per_plane: null
  # a Walker pattern's orbits (a TLE domain leaves these as they are: its orbits come from its file)
  altitude_km: 0.0
  inclination_deg: 0.0
  # delta (RAAN over 360 deg) or star (over 180 deg, no ISLs across the counter-rotating seam); null = delta
  # for a Walker pattern, detected from the spread of the planes' RAANs for a TLE file
  pattern: null
  # Walker phasing F: plane p leads plane p-1 by F * 360 / t deg
  phasing: 0
  # the planes' RAAN spread; null = 180 deg for a star, 360 deg for a delta
  raan_spread_deg: null
  raan_offset_deg: 0.0
  eccentricity: 0.0
  arg_perigee_deg: 0.0
  # a TLE domain's file, 3-line or 2-line as CelesTrak serves it; a relative path is looked up in the working
  # directory, then in hicms/data
  tle_file: null
  # a TLE domain's operational shell: the densest band of mean altitude this wide either side, and this close
  # to its median inclination; the others (parking orbits, orbit raising, de-orbiting) are left out and listed
  shell_tolerance_km: 10.0
  shell_tolerance_deg: 3.0
  # a TLE this many days from the scenario epoch is warned of, past max_age_days left out (a file with none
  # left is refused; sgp4 drifts by about a km a day in LEO)
  stale_days: 14.0
  max_age_days: 365.0
