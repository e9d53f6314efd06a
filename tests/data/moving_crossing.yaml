# A car crossing the ego's lane (tests/test_sim_moving.py): the dry two-lane road of
# dry_road.yaml, the ego at 11 m/s in the right lane (Y = 0) from X = 120 m, and a 4.5 × 1.8 m
# car crossing the road at X = 160 m from the left (Y = 4.45 m at t = 0) to the right at
# 1.5 m/s, heading −π/2. Driving straight on, the ego's footprint spans X = 160 m from
# t ≈ 3.3 s to 4.0 s, when the car's centre is at Y ≈ −0.5 … −1.5 m: inside the ego's lane,
# a collision. The car has left the left lane (its body below Y = 1.75 m, the ego's covering
# circles there above 2.26 m) from t ≈ 3.0 s, so a lane change to the left passes it with
# about 0.5 m to spare; braking and passing behind it (it leaves the right lane at ≈ 5.3 s)
# is the other way round it. The static value function has no obstacle at all: only a
# planner that sees the car in time avoids it.
name: moving_crossing
description: A car crossing the ego's lane ahead at 1.5 m/s (a moving obstacle)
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
  - kind: polygon
    vertices: [[-2.25, -0.9], [2.25, -0.9], [2.25, 0.9], [-2.25, 0.9]]
    trajectory: {t0: 0.0, dt: 8.0, poses: [[160.0, 4.45, -1.5707963], [160.0, -7.55, -1.5707963]]}
target: {x: [175.0, 230.0], y: [-1.0, 4.5]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [100.0, 240.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 9.0
expect: {reached_target: true, collision: false, left_road: false, min_clearance_m_min: 0.05}
