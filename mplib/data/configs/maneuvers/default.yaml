# Table II of Gray et al. (ACC 2012), p1-p9, at μ = 0.55, with the paper's durations τ_p and
# lane-change offsets, plus the mirrored drift maneuvers and a braking pair to the slow
# straight trim (used by braking recovery). `from`/`to` name trims in the library.
vehicle: ../vehicles/paper_car.yaml
mu: 0.55
maneuvers:
  - {name: straight_to_left_turn,  paper_id: p1, from: straight,   to: left_turn,  duration: 1.5}
  - {name: left_turn_to_straight,  paper_id: p2, from: left_turn,  to: straight,   duration: 0.5}
  - {name: straight_to_right_turn, paper_id: p3, from: straight,   to: right_turn, duration: 1.5}
  - {name: right_turn_to_straight, paper_id: p4, from: right_turn, to: straight,   duration: 0.5}
  - {name: straight_to_drift_left, paper_id: p5, from: straight,   to: drift_left, duration: 2.0}
  - {name: drift_left_to_straight, paper_id: p6, from: drift_left, to: straight,   duration: 2.0}
  - {name: lane_change_right_1,    paper_id: p7, from: straight,   to: straight,   duration: 3.7, lateral_offset: -6.16}
  - {name: lane_change_right_2,    paper_id: p8, from: straight,   to: straight,   duration: 5.2, lateral_offset: -6.09}
  - {name: lane_change_left,       paper_id: p9, from: straight,   to: straight,   duration: 8.1, lateral_offset: 6.00}
  - {name: straight_to_drift_right, from: straight,    to: drift_right, duration: 2.0}
  - {name: drift_right_to_straight, from: drift_right, to: straight,    duration: 2.0}
  - {name: brake_to_straight_slow,  from: straight,      to: straight_slow, duration: 2.0}
  - {name: straight_slow_to_straight, from: straight_slow, to: straight,    duration: 2.5}
objective:
  steer_rate: 1.0
  slip_rate: 10.0
  slip_angle: 1.0
  speed: 0.1
feedback:
  Q: [1.0, 1.0, 10.0, 1.0, 1.0, 10.0]
  R: [50.0, 50.0]
solver:
  dt: 0.05
  tol: 1.0e-9
  max_iter: 1000
  time_limit: 30.0
  homotopy_weights: [100.0, 10000.0]
  replay_substeps: 10
  landing_tolerance: 0.05
clothoid:
  a_min: 0.005
  a_max: 0.2
  L_min: 3.0
  L_max: 40.0
  n_a: 60
  n_L: 60
  sample_speeds: [5.0, 8.0, 11.0, 15.0, 20.0]
