# CGR that also knows which earth stations are up now (beyond ION, beyond the paper): whenever that changes it
# plans again without the stations down now (hicms.algorithms.cgr; docs/model.md, "Faults")
name: cgr_station
# learned (A2C) or rule (no training)
kind: rule
# flat: a CS chooses among its downlink, ISL relays and IDL partners in one action, as CGR's routes need
action_structure: flat
