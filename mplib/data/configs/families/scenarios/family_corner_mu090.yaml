# corner_drift.yaml on a built family (docs/build.md): the start trim is the built
# straight_11ms and the slow trim's maneuvers are left out, as the shipped
# scenario leaves out braking. configs/families/paper_car.yaml lists it, so
# `mplib build` solves its DP on the member for mu = 0.9; then
#   mplib plan configs/families/scenarios/family_corner_mu090.yaml --library FAMILY/index.json
name: family_corner_mu090
description: corner_drift at mu = 0.9, on a member built by mplib build
vehicle: paper_car
mu: 0.9
road:
  left:
  - [-20.0, 6.0]
  - [30.0, 6.0]
  - [30.0, 60.0]
  right:
  - [-20.0, -6.0]
  - [42.0, -6.0]
  - [42.0, 60.0]
start:
  pose: [10.0, 0.0, 0.0]
  trim: straight_11ms
reference: {kind: lane_center}
target:
  x: [32.0, 37.0]
  y: [38.0, 42.0]
primitives:
  allow: ['*']
  exclude: [straight_slow*, '*_to_straight_slow', clothoid_lane_change]
costs:
  K_r: 0.1
  K_o: 0.0
  K_r_m: 0.1
  K_p_m: 10.0
  epsilon: 0.1
  tracking_weights: [1.0, 1.0, 0.0, 0.1]
grid:
  x: [-5.0, 45.0, 1.0]
  y: [-6.0, 50.0, 1.0]
  psi_step_deg: 10.0
  coast_times: [0.25, 0.5, 1.0]
sim: {duration: 7.0}
expect: {reached_target: true, left_road: false, collision: false}
