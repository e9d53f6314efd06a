# Sec. VII-B / Fig. 8: a stopped car in the right lane of a two-lane road on ice (μ = 0.55);
# the vehicle approaches in the straight trim (11 m/s) from X0 = 160 m. The obstacle's rear
# is at X = 200 m. The planner uses the parameterised clothoid lane change (p10) and the
# stored maneuvers; drift primitives are not offered (a road, not a test track).
name: lane_change_160
description: Obstacle lane change from X0 = 160 m (paper Fig. 8)
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[80.0, 1.75], [300.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [160.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[200.0, -0.9], [204.5, -0.9], [204.5, 0.9], [200.0, 0.9]]}
target: {x: [215.0, 270.0], y: [-1.0, 4.5]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [100.0, 280.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 12.0
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, collision: false, left_road: false, braked: false,
         plan_alpha_max_deg: [0.3, 0.6], max_tracking_error_m_max: 0.2}
