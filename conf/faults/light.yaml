# Light faults: a well-run network in a temperate climate. The numbers are representative choices, not
# measurements (docs/model.md, "Faults"): optical terminals that lose lock about once a day and re-acquire in
# minutes, stations down for maintenance about once a week, safe mode about once a month per satellite, and
# rain on 2 % of the time with a 3 dB fade (the rate halved), the order ITU-R P.618 / P.837 give for Ka-band
# SGLs at European stations; fade durations of tens of minutes as in ITU-R P.1623.
name: light
intensity: 1.0
isl: {mean_up_h: 24.0, mean_down_min: 5.0}
# IDLs: longer ranges between terminals of different operators
idl: {mean_up_h: 12.0, mean_down_min: 10.0}
station: {mean_up_h: 168.0, mean_down_min: 120.0}
safe_mode: {mean_up_h: 720.0, mean_down_min: 30.0}
rain: {mean_clear_h: 24.5, mean_rain_min: 30.0, rate_factor: 0.5}
