# No faults: the contact plan happens exactly as planned (the paper's setting; every result without faults).
name: none
# multiplies every onset rate (failures and rain); 0 is the fault-free network
intensity: 1.0
# each ISL / IDL: a two-state Markov process per slot, up spells of mean_up_h hours (0: never fails) and
# outages of mean_down_min minutes on average
isl: {mean_up_h: 0.0, mean_down_min: 30.0}
idl: {mean_up_h: 0.0, mean_down_min: 30.0}
# each earth station as a whole (maintenance, outages): all its SGLs down
station: {mean_up_h: 0.0, mean_down_min: 30.0}
# each satellite: safe mode takes all its links down, its stored missions kept
safe_mode: {mean_up_h: 0.0, mean_down_min: 30.0}
# each station's weather: clear spells of mean_clear_h hours (0: never rains), rain of mean_rain_min minutes,
# while it rains every SGL rate of the station multiplied by rate_factor
rain: {mean_clear_h: 0.0, mean_rain_min: 30.0, rate_factor: 0.5}
