# A library family for the CommonRoad scenarios at urban speeds (docs/commonroad.md):
# USA_Lanker-1_1 (urban, start 7.1 m/s, goal 6-12 m/s) and USA_US101-3_3 (start 9.65 m/s, goal
# 0-9.7 m/s), dry road (mu = 0.9, the import's default). Turns up to 0.85 mu*g (radius
# 12.5 m at 9.7 m/s) where the car can hold them; the slow trim brakes towards a standstill.
vehicle: ../vehicles/paper_car.yaml
mu: [0.9]
speeds: [7.0, 9.7, 12.0]                   # straight trims [m/s]: Lanker starts at 7.1, US101 at 9.65
turns: {lateral_acceleration: [0.3, 0.6, 0.85]} # steady turns, fractions of mu*g
slow: {speed: 3.0}                         # braking recovery towards US101's goal (>= 0)
maneuvers: auto
search: {margin: 0.95, min_duration: 0.5, max_duration: 6.0, resolution: 0.25}
clothoid: {sample_speeds: [3.0, 7.0, 9.7, 12.0]}
