# Template of the goal kinds (tests/test_timed.py fills in NAME and TARGET): a straight
# two-lane road on ice (mu = 0.55), no obstacles; the ego drives lane 0 (Y = 0) at 11 m/s from X = 120 m. Only the target differs.
name: NAME
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[80.0, 1.75], [260.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [120.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
target: TARGET
primitives:
  exclude: ["*drift*", "*turn*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [100.0, 240.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [1.0, 2.0]}
clothoid:
  lengths: [10.0, 20.0]
