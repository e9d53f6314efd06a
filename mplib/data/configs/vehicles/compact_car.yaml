# A lighter compact car, to show the toolchain is not tied to one vehicle.
# Geometry and inertia are our estimates for a typical C-segment hatchback; the tire
# is the same BNP87 set (a tire fit for a lighter car would be better; see docs).
name: compact_car
mass_kg: 1300.0
yaw_inertia_kgm2: 1950.0
cg_to_front_m: 1.05
cg_to_rear_m: 1.55
half_track_m: 0.76
wheel_radius_m: 0.31
wheel_inertia_kgm2: 0.9
length_m: 4.3
width_m: 1.8
speed_eps_mps: 0.1
tire:
  mu_scaling: similarity
  lateral:
    C: 1.30
    a: [-22.1, 1011.0, 1078.0, 1.82, 0.208, 0.0, -0.354, 0.707]
  longitudinal:
    C: 1.65
    b: [-21.3, 1144.0, 49.6, 226.0, 0.069, -0.006, 0.056, 0.486]
sources:
  mass_kg: "estimate: curb weight plus driver of a C-segment hatchback"
  yaw_inertia_kgm2: "estimate: I_z ≈ 0.58·m·a·b·... ≈ 1.5 m·a·b, typical ratio for hatchbacks"
  cg_to_front_m: "estimate: 60/40 front-heavy weight split, wheelbase 2.6 m"
  cg_to_rear_m: "estimate: 60/40 front-heavy weight split, wheelbase 2.6 m"
  half_track_m: "estimate: track width 1.52 m"
  wheel_radius_m: "estimate: 205/55 R16 tire"
  wheel_inertia_kgm2: "estimate: 16-inch wheel and tire"
  length_m: "estimate: C-segment body length"
  width_m: "estimate: C-segment body width"
  speed_eps_mps: "estimate: regularisation, small against every speed the planner uses"
  tire.lateral: "BNP87 (SAE 870421) MXV8 set, as for paper_car"
  tire.longitudinal: "BNP87 (SAE 870421) MXV8 set, as for paper_car"
