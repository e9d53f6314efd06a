# A two-lane road on ice with a stopped car in the right lane at X = 200 m and a second one
# in the left lane at X = 250 m: the planner must change to the left lane and back.
name: double_lane_change
description: Double lane change around two stopped cars (two-lane road, μ = 0.55)
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[80.0, 1.75], [340.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [130.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[200.0, -0.9], [204.5, -0.9], [204.5, 0.9], [200.0, 0.9]]}
  - {kind: polygon, vertices: [[250.0, 2.6], [254.5, 2.6], [254.5, 4.4], [250.0, 4.4]]}
target: {x: [265.0, 300.0], y: [-1.0, 1.0]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [120.0, 310.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 16.0
