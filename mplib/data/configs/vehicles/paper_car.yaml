# The paper's test car (Gray et al., ACC 2012, Sec. VII-C) on a BNP87 magic-formula tire.
# Every number below has an entry in `sources`; our own estimates say so.
name: paper_car
mass_kg: 2050.0
yaw_inertia_kgm2: 3344.0
cg_to_front_m: 1.432
cg_to_rear_m: 1.472
half_track_m: 0.8125
wheel_radius_m: 0.335
wheel_inertia_kgm2: 1.2
length_m: 4.8
width_m: 1.9
speed_eps_mps: 0.1
slip_ratio_definition: drive
tire:
  mu_scaling: similarity
  combined_slip: norm
  similarity_form: magnitude
  stiffness_mu_exponent: 0.0
  lateral:
    C: 1.30
    a: [-22.1, 1011.0, 1078.0, 1.82, 0.208, 0.0, -0.354, 0.707]
  longitudinal:
    C: 1.65
    b: [-21.3, 1144.0, 49.6, 226.0, 0.069, -0.006, 0.056, 0.486]
resistance:
  enabled: false
  rolling_coefficient: 0.015
  drag_area_m2: 0.75
  air_density_kgm3: 1.2
load_transfer:
  longitudinal: false
  lateral: false
  cg_height_m: 0.55
  roll_stiffness_front: 0.6
limits:
  max_steer_rad: 0.5
  max_steer_rate_radps: 1.0
  min_rear_slip: -0.3
  max_rear_slip: 0.3
  max_rear_slip_rate_ps: 1.0
  max_wheel_torque_Nm: 3000.0
slip_controller:
  gain_ps: 40.0
  boundary_layer: 0.01
sources:
  mass_kg: "Gray et al., ACC 2012, Sec. VII-C (2050 kg)"
  yaw_inertia_kgm2: "Gray et al., ACC 2012, Sec. VII-C (3344 kg·m²)"
  cg_to_front_m: "Falcone/Borrelli group publications on the same test car (a = 1.432 m)"
  cg_to_rear_m: "Falcone/Borrelli group publications on the same test car (b = 1.472 m)"
  half_track_m: "Falcone/Borrelli group publications on the same test car (c = 0.8125 m)"
  wheel_radius_m: "Falcone/Borrelli group publications on the same test car (0.335 m)"
  wheel_inertia_kgm2: "Falcone/Borrelli group publications on the same test car (1.2 kg·m²)"
  length_m: "estimate: typical mid-size sedan/SUV body length, used only for the footprint"
  width_m: "estimate: typical mid-size body width incl. mirrors, used only for the footprint"
  speed_eps_mps: "estimate: regularisation, small against every speed the planner uses"
  tire.lateral: "BNP87 (SAE 870421) magic-formula set, as commonly reproduced for a Michelin MXV8 tyre (e.g. public MPC code n-jokic/Vehicle_MPC_control, pacajeka_init.m); load kN, angle deg"
  tire.longitudinal: "same BNP87 MXV8 set; slip in percent"
  tire.stiffness_mu_exponent: "estimate: 0 keeps the similarity method's μ-independent stiffness; see docs/model.md for the published lower stiffness on ice and snow (e ≈ 0.25)"
  resistance.rolling_coefficient: "estimate: typical passenger-car tyre on a smooth surface (0.010-0.015)"
  resistance.drag_area_m2: "estimate: C_d ≈ 0.32 times frontal area ≈ 2.3 m² for a mid-size car"
  resistance.air_density_kgm3: "ISA sea-level air density, rounded (1.225 kg/m³)"
  load_transfer.cg_height_m: "estimate: typical mid-size sedan CoG height"
  load_transfer.roll_stiffness_front: "estimate: front-biased roll stiffness of a production car (understeer)"
  limits.max_steer_rad: "estimate: road-wheel angle of a passenger car at full lock ≈ 0.5 rad"
  limits.max_steer_rate_radps: "estimate: active front steering actuator rate"
  limits.min_rear_slip: "estimate: braking slip range of the slip controller"
  limits.max_rear_slip: "estimate: driving slip range of the slip controller"
  limits.max_rear_slip_rate_ps: "estimate: slip-controller bandwidth"
  limits.max_wheel_torque_Nm: "estimate: brake/drive torque per rear wheel"
  slip_controller.gain_ps: "estimate: sliding-mode gain, a time constant of 25 ms"
  slip_controller.boundary_layer: "estimate: boundary layer that avoids chattering"
