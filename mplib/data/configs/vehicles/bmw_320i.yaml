# CommonRoad vehicle type 2 (BMW 320i): the car a CommonRoad solution declaring vehicle
# type 2 is checked as (size, kinematic model). Numbers from Althoff & Würsching,
# "CommonRoad: Vehicle Models" (2020), Tab. 6 and 7, as shipped by the PyPI package
# commonroad-vehicle-models 3.0.2 (vehiclemodels/parameters/parameters_vehicle2.yaml and
# parameters_tire.yaml; read with vehiclemodels.parameters_vehicle2()). "CR:" below names the
# key there. Every number has an entry in `sources`; our own estimates say so.
#
# Tire: CommonRoad's multi-body model uses the Pacejka pure-slip formula with D = p_d·Fz,
# B·C·D = p_k·Fz, constant C and E (vehiclemodels/utils/tire_model.py). That is the BNP87
# form of our tire with a1 = b1 = b3 = b5 = a6 = a7 = b6 = b7 = 0, the loads in kN, the slip
# angle in degrees and the slip ratio in percent, so the numbers below are CommonRoad's
# converted, not fitted: a2 = 1000·p_dy1, a3·sin(atan(a5·Fz)) = (π/180)·1000·|p_ky1|·Fz
# (a4 = 1 and a5 = 1e-4 make it linear in Fz to 1e-7 relative up to 10 kN), a8 = p_ey1,
# b2 = 1000·p_dx1, b4 = 1000·p_kx1/100, b8 = p_ex1. Not carried over (our tire has none):
# the camber terms (zero at zero camber), the shifts p_hx1 (0.12 % slip), p_vx1, p_hy1,
# p_vy1, and the combined-slip weights r_* (our combined slip is the `norm` method,
# docs/model.md).
name: bmw_320i
mass_kg: 1093.2952334674046
yaw_inertia_kgm2: 1791.5995300122856
cg_to_front_m: 1.1561957064
cg_to_rear_m: 1.4227170936
half_track_m: 0.687705
wheel_radius_m: 0.344
wheel_inertia_kgm2: 1.7
length_m: 4.508
width_m: 1.61
speed_eps_mps: 0.1
slip_ratio_definition: drive
tire:
  mu_scaling: similarity
  combined_slip: norm
  similarity_form: magnitude
  stiffness_mu_exponent: 0.0
  lateral:
    C: 1.3507
    a: [0.0, 1048.9, 3825761.72, 1.0, 0.0001, 0.0, 0.0, -0.0074722]
  longitudinal:
    C: 1.6411
    b: [0.0, 1173.9, 0.0, 223.03, 0.0, 0.0, 0.0, 0.46403]
resistance:
  enabled: false
  rolling_coefficient: 0.015
  drag_area_m2: 0.62
  air_density_kgm3: 1.2
load_transfer:
  longitudinal: false
  lateral: false
  cg_height_m: 0.5748689544000001
  roll_stiffness_front: 0.5546
limits:
  max_steer_rad: 1.066
  max_steer_rate_radps: 0.4
  min_rear_slip: -0.3
  max_rear_slip: 0.3
  max_rear_slip_rate_ps: 1.0
  max_wheel_torque_Nm: 2162.5
slip_controller:
  gain_ps: 40.0
  boundary_layer: 0.01
low_speed:
  kinematic_below_mps: 2.0
  dynamic_above_mps: 5.0
  relaxation_time_s: 0.1
sources:
  mass_kg: "CR: m (Althoff & Würsching 2020, Tab. 6)"
  yaw_inertia_kgm2: "CR: I_z"
  cg_to_front_m: "CR: a"
  cg_to_rear_m: "CR: b"
  half_track_m: "CR: mean of T_f/2 = 0.69342 and T_r/2 = 0.68199 (our model has one track)"
  wheel_radius_m: "CR: R_w"
  wheel_inertia_kgm2: "CR: I_y_w"
  length_m: "CR: l (4.508 m, the footprint the checker uses)"
  width_m: "CR: w (1.61 m)"
  speed_eps_mps: "estimate: regularisation of the slip definitions, as paper_car"
  tire.lateral.C: "CR tire: p_cy1"
  tire.lateral.a: "CR tire: p_dy1, p_ky1, p_ey1 converted to BNP87 form (see the header); a4, a5 ours (exact to 1e-7)"
  tire.longitudinal.C: "CR tire: p_cx1"
  tire.longitudinal.b: "CR tire: p_dx1, p_kx1, p_ex1 converted to BNP87 form (see the header)"
  tire.stiffness_mu_exponent: "estimate: 0, as paper_car (μ-independent stiffness)"
  resistance.rolling_coefficient: "estimate: typical passenger-car tyre (0.010-0.015); off, as CommonRoad's models"
  resistance.drag_area_m2: "estimate: C_d ≈ 0.29 times frontal area ≈ 2.1 m² for a compact sedan"
  resistance.air_density_kgm3: "ISA sea-level air density, rounded (1.225 kg/m³)"
  load_transfer.cg_height_m: "CR: h_cg"
  load_transfer.roll_stiffness_front: "estimate: front share of the suspension spring rates, CR: K_sf/(K_sf + K_sr)"
  limits.max_steer_rad: "CR: steering.max (1.066 rad, the checker's bound)"
  limits.max_steer_rate_radps: "CR: steering.v_max (0.4 rad/s, the checker's bound)"
  limits.min_rear_slip: "estimate: braking slip range of the slip controller, as paper_car"
  limits.max_rear_slip: "estimate: driving slip range of the slip controller, as paper_car"
  limits.max_rear_slip_rate_ps: "estimate: slip-controller bandwidth, as paper_car"
  limits.max_wheel_torque_Nm: "estimate from CR: longitudinal.a_max = 11.5 m/s²: m·a_max·R_w/2 per rear wheel"
  slip_controller.gain_ps: "estimate: sliding-mode gain, as paper_car"
  slip_controller.boundary_layer: "estimate: boundary layer, as paper_car"
  low_speed: "estimate: CommonRoad's ST/MB models switch to the kinematic model below 0.1 m/s (vehicle_dynamics_st.py, vehicle_dynamics_mb.py); ours blends over 2-5 m/s so that the fixed-step RK4 (0.05 s) of the maneuvers and the MPC stays stable, and below 2 m/s v²·tan(δ_max)/(a+b) ≤ μg for μ ≥ 0.29 (docs/model.md)"
