# Test fixture (not a shipped scenario): the right-angle corner of Gray et al. (ACC 2012),
# Sec. VII-A, with one obstacle of each kind and most keys set away from their defaults.
name: corner_test
description: right-angle left corner on ice, drifting allowed
vehicle: ../../configs/vehicles/paper_car.yaml
mu: 0.55
library: ../../build/paper_car.h5
road:
  centerline: [[-50.0, 0.0], [34.5, 0.0], [34.5, 60.0]]
  width: 8.0
  lanes: 2
start:
  pose: [0.0, -2.0, 0.0]
  trim: straight
reference:
  kind: lane_center
  lane: 0
  speed: 11.0
obstacles:
  - kind: circle
    center: [20.0, 2.0]
    radius: 1.0
    appear_time: 1.5
  - kind: polygon
    vertices: [[36.0, 20.0], [38.0, 20.0], [38.0, 22.0], [36.0, 22.0]]
    appear_distance: 30.0
target:
  x: [32.0, 37.0]
  y: [38.0, 42.0]
primitives:
  allow: ["*"]
  exclude: ["drift*", "p6"]
costs:
  K_r: 2.0
  K_o: 5.0
  K_r_m: 2.0
  K_p_m: 50.0
  epsilon: 0.2
  tracking_weights: [1.0, 5.0, 1.0, 2.0]
grid:
  x: [-10.0, 45.0, 1.0]
  y: [-5.0, 50.0, 1.0]
  psi_step_deg: 7.5
  coast_times: [0.0, 0.25, 0.5, 1.0]
footprint:
  kind: circles
  n: 4
sim:
  duration: 8.0
  driver: attentive
  plant:
    mu: 0.5
    noise_std: [0.01, 0.01, 0.001, 0.01, 0.01, 0.001]
    seed: 3
