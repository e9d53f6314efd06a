"""Driver models of the semi-autonomous runs (paper Sec. VII-B/C)."""

from __future__ import annotations

import math

import numpy as np

from mplib.planning.geometry import Polyline
from mplib.sim.settings import DriverSettings


class LaneKeeper:
    """A driver who keeps the lane: steering on path-aligned errors, a throttle on speed.

    Parameters
    ----------
    lane : Polyline
        The lane centre the driver follows.
    speed : float
        The driver's speed ẋ_ref [m/s].
    trim_input : array (2,)
        The straight trim's input (its σ_r holds the speed) [rad, -].
    settings : DriverSettings
    """

    def __init__(self, lane: Polyline, speed: float, trim_input: np.ndarray,
                 settings: DriverSettings) -> None:
        self.lane, self.speed, self.settings = lane, float(speed), settings
        self.trim_input = np.asarray(trim_input, float)

    def input(self, xi: np.ndarray) -> np.ndarray:
        """[δ_f, σ_r] for the measured state ξ."""
        proj = self.lane.project(xi[:2])
        e_lat = float(proj.offset)
        e_psi = math.remainder(float(xi[2] - proj.heading), 2 * math.pi)
        s = self.settings
        steer = -s.k_lat * e_lat - s.k_psi * e_psi
        slip = self.trim_input[1] + s.k_speed * (self.speed - xi[3])
        return np.array([steer, slip])
