"""Numbers from the paper's tables (Gray et al., ACC 2012), for side-by-side reports only.

Nothing in mplib is tuned to these values; they are printed next to ours.
"""

TABLE_I = {
    # paper_id: (description, body_state [ẋ m/s, ẏ m/s, ψ̇ rad/s], input [δ_f rad, σ_r -])
    "q1": ("straight", (11.0, 0.0, 0.0), (0.0, 0.0015)),
    "q2": ("left turn", (11.0, 0.02, 0.27), (0.09, 0.0015)),
    "q3": ("right turn", (11.0, -0.02, -0.27), (-0.09, 0.0015)),
    "q4": ("drift left", (8.0, -1.09, 0.50), (0.0, 0.1)),
}

TABLE_II = {
    # paper_id: (description, from, to, displacement [ΔX m, ΔY m, Δψ rad], duration τ_p [s])
    "p1": ("straight to left turn", "q1", "q2", (16.58, 1.61, 0.28), 1.5),
    "p2": ("left turn to straight", "q2", "q1", (5.53, 0.08, 0.02), 0.5),
    "p3": ("straight to right turn", "q1", "q3", (16.58, -1.61, -0.28), 1.5),
    "p4": ("right turn to straight", "q3", "q1", (5.53, -0.08, -0.02), 0.5),
    "p5": ("straight to drift", "q1", "q4", (17.19, 3.59, 0.77), 2.0),
    "p6": ("drift to straight", "q4", "q1", (17.19, 3.59, 0.77), 2.0),
    "p7": ("right lane-change 1", "q1", "q1", (39.67, -6.16, 0.0), 3.7),
    "p8": ("right lane-change 2", "q1", "q1", (55.14, -6.09, 0.0), 5.2),
    "p9": ("left lane-change", "q1", "q1", (87.93, 6.00, 0.0), 8.1),
}
