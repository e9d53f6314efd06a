# Dry-road (μ = 0.9) counterpart of lane_change_120 (paper Sec. VII-B, Fig. 8): a stopped car
# in the right lane of the same two-lane road, approached at 11 m/s in the straight trim of
# the dry library (libraries/paper_car_mu090.h5, same trim speeds as on ice). The car's rear
# is only 20 m ahead of the start (X = 140 m from X0 = 120 m). The dry road's larger lateral
# acceleration limit (eq. 10: k·μ·g = 3.97 m/s² vs 2.44 on ice) admits sharper clothoid lane
# changes: with the same costs and grid the closest start from which a plan exists is 18 m
# before the car on dry road, 23 m on ice (`mplib plan --from X,0,0,straight` on
# lane_change_160 with the ice library), so this scenario is feasible only on dry road.
# Drift primitives are not offered (a road, not a test track).
name: dry_road
description: Late obstacle lane change on a dry road (μ = 0.9), stopped car 20 m ahead
vehicle: paper_car
mu: 0.9
library: paper_car_mu090
road:
  centerline: [[80.0, 1.75], [300.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [120.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[140.0, -0.9], [144.5, -0.9], [144.5, 0.9], [140.0, 0.9]]}
target: {x: [155.0, 210.0], y: [-1.0, 4.5]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [100.0, 220.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
# The lane change ends ≈ 3.3 s after the start, inside the target (X ≥ 155 m); 6 s (66 m)
# leaves time for the tracking controller to settle in the left lane before X = 186 m.
sim:
  duration: 6.0
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, collision: false, left_road: false, braked: false,
         plan_alpha_max_deg: [1.0, 2.5], max_tracking_error_m_max: 0.2}
