# A mega-constellation beyond the paper: 5,046 satellites from nine real systems (sources in each domain file)
defaults:
  - /domain/mega@domains.STARLINK_S1: starlink_s1
  - /domain/mega@domains.STARLINK_S2: starlink_s2
  - /domain/mega@domains.STARLINK_S3: starlink_s3
  - /domain/mega@domains.STARLINK_S4: starlink_s4
  - /domain/mega@domains.ONEWEB: oneweb
  - /domain/mega@domains.IRIDIUM: iridium
  - /domain/mega@domains.GPS: gps
  - /domain/mega@domains.GALILEO: galileo
  - /domain/mega@domains.GLOBALSTAR: globalstar
  - _self_

name: mega
description: "Starlink (4 shells), OneWeb, Iridium, GPS, Galileo, Globalstar: 5,046 satellites"
auxiliary_pairs: null
# slot 0: null = time.epoch_utc (a scenario flying TLE files: their epoch); or an ISO 8601 date-time
epoch_utc: null
