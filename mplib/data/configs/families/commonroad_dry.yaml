# The general CommonRoad family (docs/commonroad.md, docs/build.md): CommonRoad's vehicle
# type 2 (BMW 320i, the car a solution declaring type 2 is checked as) on a dry road
# (mu = 0.9, the import's default), straight trims from standstill to 30 m/s every 2 m/s.
# At each speed: steady turns left and right up to what the car holds (a turn it cannot hold,
# or that needs more steer than the solver's range, is left out and reported), speed changes
# to the neighbouring speeds (at 0 m/s: the launch from rest and the stop to rest), and the
# clothoid lane change p10. Why 2 m/s: docs/build.md ("The speed spacing of commonroad_dry").
vehicle: ../vehicles/bmw_320i.yaml
mu: [0.9]
speeds: {from: 0.0, to: 30.0, step: 2.0}   # straight trims [m/s]; 0 is the trim at rest
turns: {lateral_acceleration: [0.3, 0.6]}  # steady turns, fractions of mu*g (docs/build.md: why not 0.85)
maneuvers: auto
search: {margin: 0.95, min_duration: 0.5, max_duration: 6.0, resolution: 0.25}
# eq. 10's k sampled across the family's speeds above the kinematic blend
clothoid: {sample_speeds: [6.0, 10.0, 14.0, 18.0, 22.0, 26.0, 30.0]}
