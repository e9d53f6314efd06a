# A library family for the paper's car (Gray et al., ACC 2012): one library per road
# friction, every trim and every maneuver duration chosen by `mplib build` (docs/build.md).
# No duration is set by hand: each maneuver gets the shortest one (0.25 s steps, 0.5-6 s)
# at which its OCP converges with the front tires' utilisation within the margin.
vehicle: ../vehicles/paper_car.yaml
mu: [0.3, 0.55, 0.9]                       # ice-like snow, the paper's road, dry asphalt
speeds: [8.0, 11.0, 14.0]                  # straight trims [m/s]
turns: {lateral_acceleration: [0.3, 0.6]}  # steady turns left and right, fractions of mu*g
drift: {rear_slip_ratio: 0.1}              # the paper's drift input (front steer 0)
slow: {speed: 5.0}                         # braking recovery target [m/s]
maneuvers: auto
search: {margin: 0.95, min_duration: 0.5, max_duration: 6.0, resolution: 0.25}
# The DP of these scenarios (the corner and a lane change at mu = 0.55 and 0.9) is
# solved on the member for each one's mu and stored in it (about 5-8 s each on a 1 m grid).
scenarios: [scenarios/family_corner_mu055.yaml, scenarios/family_corner_mu090.yaml,
            scenarios/family_lane_change_mu055.yaml, scenarios/family_lane_change_mu090.yaml]
