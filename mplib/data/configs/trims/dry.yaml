# Dry-road variant of default.yaml: the same trim specs (Table I plus drift_right and
# straight_slow) at μ = 0.9 instead of 0.55, to show nothing in the toolchain is tied to ice.
# Each trim fixes two of vx [m/s], vy [m/s], yaw_rate [rad/s], front_steer [rad],
# rear_slip_ratio [-]. paper_id marks the four Table I trims only (the paper's numbers are
# for μ = 0.55, so the comparison table `mplib trims` prints is for orientation, not a check).
vehicle: ../vehicles/paper_car.yaml
mu: 0.9
trims:
  - name: straight
    paper_id: q1
    fix: {vx: 11.0, front_steer: 0.0}
    branch: normal
    turn: straight
  # Same speed and steer as on ice: ψ̇ ≈ 0.337 rad/s is set by the geometry (near-neutral
  # steer), only the slip angles shrink/ẏ changes with the stiffer dry-road tire.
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
  # The paper's drift inputs δ_f = 0, σ_r = 0.1 still have a drift equilibrium at μ = 0.9
  # (checked with TrimSolver.all_roots: two mirror roots, nothing else), so they are kept:
  # ẋ = 10.41 m/s, ẏ = -1.881 m/s, ψ̇ = 0.695 rad/s, β = -10.2°, unstable (max Re λ = +1.85).
  # On dry road the drift is faster (7.30 m/s on ice) — close to the 11 m/s straight trim.
  # A larger σ_r gives slower drifts (0.15: 8.61 m/s, β = -11.9°; 0.2: 7.63 m/s, β = -13.2°),
  # which we do not need.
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
