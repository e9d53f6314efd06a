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
# Y step 0.5 m, from the road's right edge: both lane centres (Y = 0 and 3.5 m) are grid
# nodes. On a 1 m grid from Y = -3 the left-lane centre lies between the nodes Y = 3 and 4,
# and the return lane change (ΔY = -3.5 m) from the node Y = 3 lands at Y = -0.5, half on
# the node Y = -1 whose footprint is off the road; below min_reachable_weight (0.75), the
# node Y = 3 is unreachable, so is Y = 3.5, and J at the start was inf.
grid: {x: [120.0, 310.0, 1.0], y: [-2.0, 5.5, 0.5], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 16.0
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, collision: false, left_road: false, braked: false,
         max_tracking_error_m_max: 0.2}
