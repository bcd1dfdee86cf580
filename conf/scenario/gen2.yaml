# About 40,000 satellites beyond the paper: Starlink's Gen2 shells, Kuiper and OneWeb's second generation as
# filed (39,596 satellites in 15 domains; sources in each domain file). A scale test of the contact plan and the
# env (make bench), not a scenario of the paper's experiments.
defaults:
  - /domain/gen2@domains.STARLINK_G2_340: starlink_g2_340
  - /domain/gen2@domains.STARLINK_G2_345: starlink_g2_345
  - /domain/gen2@domains.STARLINK_G2_350: starlink_g2_350
  - /domain/gen2@domains.STARLINK_G2_360: starlink_g2_360
  - /domain/gen2@domains.STARLINK_G2_525: starlink_g2_525
  - /domain/gen2@domains.STARLINK_G2_530: starlink_g2_530
  - /domain/gen2@domains.STARLINK_G2_535: starlink_g2_535
  - /domain/gen2@domains.STARLINK_G2_604: starlink_g2_604
  - /domain/gen2@domains.STARLINK_G2_614: starlink_g2_614
  - /domain/gen2@domains.KUIPER_630: kuiper_630
  - /domain/gen2@domains.KUIPER_610: kuiper_610
  - /domain/gen2@domains.KUIPER_590: kuiper_590
  - /domain/gen2@domains.ONEWEB_G2_POLAR: oneweb_g2_polar
  - /domain/gen2@domains.ONEWEB_G2_55: oneweb_g2_55
  - /domain/gen2@domains.ONEWEB_G2_40: oneweb_g2_40
  - _self_

name: gen2
description: "Starlink Gen2 (9 shells), Kuiper (3 shells), OneWeb Gen2 (3 shells): 39,596 satellites"
auxiliary_pairs: null
# slot 0: null = time.epoch_utc (a scenario flying TLE files: their epoch); or an ISO 8601 date-time
epoch_utc: null
