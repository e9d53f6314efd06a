# Synthetic (tests/test_timed.py): overtake.yaml with a time-only goal, as CommonRoad's
# US101 scenarios have: be anywhere on the road, clear of the car, at t = 8 s exactly (the
# box is the whole road, so J = 0 everywhere and gives the search no direction).
name: follow_time
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[80.0, 1.75], [300.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [120.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[-2.25, -0.9], [2.25, -0.9], [2.25, 0.9], [-2.25, 0.9]],
     trajectory: {t0: 0.0, dt: 0.5, poses: [[160.00, 0.0, 0.0], [162.50, 0.0, 0.0], [165.00, 0.0, 0.0], [167.50, 0.0, 0.0], [170.00, 0.0, 0.0], [172.50, 0.0, 0.0], [175.00, 0.0, 0.0], [177.50, 0.0, 0.0], [180.00, 0.0, 0.0], [182.50, 0.0, 0.0], [185.00, 0.0, 0.0], [187.50, 0.0, 0.0], [190.00, 0.0, 0.0], [192.50, 0.0, 0.0], [195.00, 0.0, 0.0], [197.50, 0.0, 0.0], [200.00, 0.0, 0.0], [202.50, 0.0, 0.0], [205.00, 0.0, 0.0], [207.50, 0.0, 0.0], [210.00, 0.0, 0.0], [212.50, 0.0, 0.0], [215.00, 0.0, 0.0], [217.50, 0.0, 0.0], [220.00, 0.0, 0.0], [222.50, 0.0, 0.0], [225.00, 0.0, 0.0], [227.50, 0.0, 0.0], [230.00, 0.0, 0.0], [232.50, 0.0, 0.0], [235.00, 0.0, 0.0], [237.50, 0.0, 0.0], [240.00, 0.0, 0.0], [242.50, 0.0, 0.0], [245.00, 0.0, 0.0], [247.50, 0.0, 0.0], [250.00, 0.0, 0.0], [252.50, 0.0, 0.0], [255.00, 0.0, 0.0], [257.50, 0.0, 0.0], [260.00, 0.0, 0.0]]}}
target: {x: [100.0, 280.0], y: [-3.0, 7.0], time: [8.0, 8.0]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [100.0, 280.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
