# Sec. VII-A / Fig. 7: a right-angle left corner on ice (μ = 0.55), entered at 11 m/s in the
# straight trim. Road: 9 m wide legs with square corners. The vehicle starts 20 m before the
# corner's inner edge; the sharpest non-drifting turn (straight -> left_turn, radius ≈ 33 m)
# needs about 39 m of run-out in X and leaves the road, while straight -> drift -> straight
# turns the corner within 20 m (see docs/planning.md; `mplib plan ... --exclude 'drift*'`).
name: corner_drift
description: Agile corner on ice with drift primitives (paper Sec. VII-A, Fig. 7)
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  left:  [[-20.0, 6.0], [30.0, 6.0], [30.0, 60.0]]
  right: [[-20.0, -6.0], [42.0, -6.0], [42.0, 60.0]]
start: {pose: [10.0, 0.0, 0.0], trim: straight}
reference:
  kind: lane_center
target: {x: [32.0, 37.0], y: [38.0, 42.0]}
primitives:
  allow: ["*"]
  exclude: ["lane_change_*", "brake_*", "straight_slow_*", "clothoid_lane_change"]
costs: {K_r: 0.1, K_o: 0.0, K_r_m: 0.1, K_p_m: 10.0, epsilon: 0.1,
        tracking_weights: [1.0, 1.0, 0.0, 0.1]}
grid: {x: [-5.0, 45.0, 1.0], y: [-6.0, 50.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0]}
sim:
  duration: 7.0
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, left_road: false, collision: false, drift_time_s_min: 1.0,
         plan_alpha_max_deg: [4.0, 8.0], max_tracking_error_m_max: 0.5, mpc_failures_max: 0}
