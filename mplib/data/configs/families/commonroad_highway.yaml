# A library family for the CommonRoad highway scenarios (docs/commonroad.md): the two
# ZAM_Tutorial-1 roads (22 m/s) and the A9 motorway (28.3 m/s), dry road (mu = 0.9, the
# import's default). A highway needs straight driving, lane changes (the clothoid lane
# change p10 of every library) and speed changes; gentle turns follow the road's bends.
vehicle: ../vehicles/paper_car.yaml
mu: [0.9]
speeds: [22.0, 28.3]                       # straight trims [m/s]
turns: {lateral_acceleration: [0.15, 0.3]} # steady turns left and right, fractions of mu*g
slow: {speed: 16.0}                        # braking target below the tutorials' 22 m/s
maneuvers: auto
search: {margin: 0.95, min_duration: 0.5, max_duration: 8.0, resolution: 0.25}
# eq. 10's k sampled across the highway speeds (the lane change's feasibility test there)
clothoid: {sample_speeds: [16.0, 22.0, 28.3]}
