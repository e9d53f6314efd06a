# A tiny bmw_320i family for the low-speed end-to-end tests (issue 21 §2): the general
# family's spec (configs/families/commonroad_dry.yaml) cut to 0-6 m/s, so that it builds in
# the suite. Straight trims at 0, 2, 4, 6 m/s (0 is the trim at rest), turns at 0.3 and 0.6
# mu*g, speed changes to the neighbours (the launch from rest and the stop to rest), and
# the clothoid lane change sampled at 6 m/s.
vehicle: bmw_320i
mu: [0.9]
speeds: {from: 0.0, to: 6.0, step: 2.0}
turns: {lateral_acceleration: [0.3, 0.6]}
maneuvers: auto
search: {margin: 0.95, min_duration: 0.5, max_duration: 6.0, resolution: 0.25}
clothoid: {sample_speeds: [6.0]}
