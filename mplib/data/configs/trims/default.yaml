# Table I of Gray et al. (ACC 2012) at μ = 0.55, plus drift_right (mirror image of
# drift_left) and straight_slow (for braking recovery). Each trim fixes two of
# vx [m/s], vy [m/s], yaw_rate [rad/s], front_steer [rad], rear_slip_ratio [-].
vehicle: ../vehicles/paper_car.yaml
mu: 0.55
trims:
  - name: straight
    paper_id: q1
    fix: {vx: 11.0, front_steer: 0.0}
    branch: normal
    turn: straight
  - name: left_turn
    paper_id: q2
    fix: {vx: 11.0, front_steer: 0.09}
    branch: normal
    turn: left
  - name: right_turn
    paper_id: q3
    fix: {vx: 11.0, front_steer: -0.09}
    branch: normal
    turn: right
  # The paper's drift inputs (δ_f = 0, σ_r = 0.1); the speed is solved for.
  - name: drift_left
    paper_id: q4
    fix: {front_steer: 0.0, rear_slip_ratio: 0.1}
    branch: drift
    turn: left
  - name: drift_right
    fix: {front_steer: 0.0, rear_slip_ratio: 0.1}
    branch: drift
    turn: right
  - name: straight_slow
    fix: {vx: 7.0, front_steer: 0.0}
    branch: normal
    turn: straight
