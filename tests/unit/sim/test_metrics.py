"""Run metrics that mean what they say: β and slip angles masked at low speed, one α_max."""

import math

import numpy as np

from mplib.plots.maneuvers import front_slip_angle
from mplib.sim.closed_loop import MIN_SLIP_SPEED_MPS, masked_slip_angles, sideslip


def test_sideslip_is_masked_below_the_documented_speed():
    """Regression: at a stop atan2(ẏ, ẋ) swung to ±180° and counted as drifting."""
    state = np.zeros((3, 6))
    state[0, 3:5] = [10.0, 1.0]          # moving: β = atan(0.1)
    state[1, 3:5] = [-1e-3, 1e-4]        # standing still: atan2 would give ≈ 174°
    state[2, 3:5] = [0.0, MIN_SLIP_SPEED_MPS]
    beta = sideslip(state)
    assert beta[0] == np.arctan2(1.0, 10.0) and np.isnan(beta[1])
    assert beta[2] == math.pi / 2  # exactly at the threshold it is defined
    alpha = masked_slip_angles(state, np.ones((3, 4)))
    assert np.isnan(alpha[1]).all() and np.isfinite(alpha[[0, 2]]).all()


def test_front_slip_is_the_wheel_that_defines_alpha_max():
    """α_max is the largest |α| of the two front wheels (not their mean): the plotted
    front slip angle's max |·| is that number."""
    alpha = np.array([[0.10, 0.12, 0.0, 0.0], [-0.14, -0.13, 0.0, 0.0], [np.nan] * 4])
    front = front_slip_angle(alpha)
    assert front[:2].tolist() == [0.12, -0.14] and np.isnan(front[2])
    assert np.nanmax(np.abs(front)) == np.nanmax(np.abs(alpha[:, :2]))
