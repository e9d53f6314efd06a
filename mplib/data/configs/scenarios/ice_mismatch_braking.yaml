# Paper Fig. 12 (braking recovery): a stopped car A in the right lane is passed on the left;
# while passing, a second stopped car B comes into view in the left lane 25 m behind A. At
# 11 m/s no lane change back fits into the gap (eq. 10 limits the curvature to k·μ·g/ẋ²),
# so the planner finds no feasible plan: the controller brakes towards the slow straight
# trim — the curvature limit grows as 1/ẋ² — and keeps replanning until a feasible lane
# change appears, then releases the brake and returns to the right lane. The road is icier
# than the library assumes (plant μ = 0.45, library μ = 0.55): the controller tracks with a
# mismatched model throughout.
name: ice_mismatch_braking
description: A second car appears in the passing lane; braking recovers a feasible plan (Fig. 12)
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[80.0, 1.75], [300.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [150.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[200.0, -0.9], [204.5, -0.9], [204.5, 0.9], [200.0, 0.9]]}
  - {kind: polygon, vertices: [[230.0, 2.6], [234.5, 2.6], [234.5, 4.4], [230.0, 4.4]],
     appear_distance: 30.0}
target: {x: [245.0, 275.0], y: [-1.0, 1.0]}
primitives:
  exclude: ["*drift*", "brake_*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
# min_reachable_weight 0.5: the return between the two cars at 7 m/s is a thin reachable set
# that the default (0.75) erases on this 1 m grid (docs/planning.md, grid error).
grid: {x: [100.0, 280.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0, min_reachable_weight: 0.5,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [6.0, 7.0, 8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 14.0
  replan_dt: 0.25
  plant: {mu: 0.45}
  braking_recovery: true
  brake_to_trim: straight_slow
  brake_deceleration: 3.0
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, collision: false, left_road: false, braked: true}
