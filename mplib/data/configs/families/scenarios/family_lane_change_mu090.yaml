# lane_change_120.yaml on a built family (docs/build.md): the start trim is the built
# straight_11ms and the slow trim's maneuvers are left out, as the shipped
# scenario leaves out braking. configs/families/paper_car.yaml lists it, so
# `mplib build` solves its DP on the member for mu = 0.9; then
#   mplib plan configs/families/scenarios/family_lane_change_mu090.yaml --library FAMILY/index.json
name: family_lane_change_mu090
description: lane_change_120 at mu = 0.9, on a member built by mplib build
vehicle: paper_car
mu: 0.9
road:
  centerline:
  - [80.0, 1.75]
  - [300.0, 1.75]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start:
  pose: [120.0, 0.0, 0.0]
  trim: straight_11ms
reference: {kind: lane_center, lane: 0}
obstacles:
- kind: polygon
  vertices:
  - [200.0, -0.9]
  - [204.5, -0.9]
  - [204.5, 0.9]
  - [200.0, 0.9]
target:
  x: [215.0, 270.0]
  y: [-1.0, 4.5]
primitives:
  exclude: ['*drift*', straight_slow*, '*_to_straight_slow']
costs:
  K_r: 1.0
  K_o: 20.0
  K_r_m: 1.0
  K_p_m: 1000.0
  epsilon: 0.5
  tracking_weights: [1.0, 10.0, 1.0, 0.2]
grid:
  x: [100.0, 280.0, 1.0]
  y: [-3.0, 7.0, 1.0]
  psi_step_deg: 10.0
  coast_times: [0.25, 0.5, 1.0, 2.0]
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim: {duration: 12.0}
expect:
  reached_target: true
  collision: false
  left_road: false
  braked: false
