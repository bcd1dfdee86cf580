# Heavy faults: a stressed network (docs/model.md, "Faults"; representative choices, not measurements). At
# 100 s slots an ISL is down about 11 % of the time, an IDL 25 %, a station 14 %, a satellite in safe mode
# 1.4 %, and rain falls 10 % of the time with a 6 dB fade (a quarter of the rate), the order of a tropical
# station's Ka-band SGL (ITU-R P.618 / P.837). `faults=heavy faults.intensity=0.25,0.5,0.75,1` scales the
# onset rates for the points between none and heavy.
name: heavy
intensity: 1.0
isl: {mean_up_h: 2.0, mean_down_min: 15.0}
idl: {mean_up_h: 1.0, mean_down_min: 20.0}
station: {mean_up_h: 24.0, mean_down_min: 240.0}
safe_mode: {mean_up_h: 72.0, mean_down_min: 60.0}
rain: {mean_clear_h: 9.0, mean_rain_min: 60.0, rate_factor: 0.25}
