# ESA's ESTRACK core network: ten real earth stations (coordinates and sources in hicms/data/estrack.csv)
name: estrack
# a CSV relative to hicms/data (name, latitude_deg, longitude_deg, altitude_m and optionally source), or null
# and the stations inline: [{name, latitude_deg, longitude_deg, altitude_m, source}, ...]
stations_file: estrack.csv
stations: []
# antennas usable at once per station; null = unlimited (the paper sets no limit)
antennas_per_station: null
