# Paper Sec. VII-B, Fig. 9: a semi-autonomous drive on ice (μ = 0.55). A driver keeps the
# right lane at 11 m/s; a stopped car comes into view 110 m ahead. The planner replans every
# 0.25 s; the controller takes over
#   attentive:  only once the planned path's α_max exceeds takeover_alpha_max_deg, and
#   distracted: as soon as the threat is detected (so it follows a gentler path).
# The threshold (0.3°) is set for our car: its clothoid lane changes need far smaller front
# slip angles than the paper's 3.7° (see docs/planning.md).
name: semi_attentive
description: Semi-autonomous obstacle avoidance, attentive driver (paper Fig. 9)
vehicle: paper_car
mu: 0.55
library: paper_car_mu055
road:
  centerline: [[40.0, 1.75], [300.0, 1.75]]
  width: 7.5
  lanes: 2
  lane_width: 3.5
start: {pose: [60.0, 0.0, 0.0], trim: straight}
reference: {kind: lane_center, lane: 0}
obstacles:
  - {kind: polygon, vertices: [[200.0, -0.9], [204.5, -0.9], [204.5, 0.9], [200.0, 0.9]],
     appear_distance: 110.0}
target: {x: [215.0, 270.0], y: [-1.0, 4.5]}
primitives:
  exclude: ["*drift*"]
costs: {K_r: 1.0, K_o: 20.0, K_r_m: 1.0, K_p_m: 1000.0, epsilon: 0.5,
        tracking_weights: [1.0, 10.0, 1.0, 0.2]}
grid: {x: [55.0, 280.0, 1.0], y: [-3.0, 7.0, 1.0], psi_step_deg: 10.0,
       coast_times: [0.25, 0.5, 1.0, 2.0]}
clothoid:
  lengths: [8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0]
sim:
  duration: 20.0
  replan_dt: 0.25
  driver: attentive
  takeover_alpha_max_deg: 0.3
# The outcome `mplib simulate` checks (exit 4 on a miss; docs/scenarios.md#expect).
expect: {reached_target: true, collision: false, left_road: false, takeover: true,
         plan_alpha_max_deg: [0.3, 1.0]}
