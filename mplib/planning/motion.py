"""Motion along primitives in the plane (numpy only; used by the planner and the plots)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def trim_arc(body_state: npt.ArrayLike, pose: npt.ArrayLike, times: npt.ArrayLike
             ) -> np.ndarray:
    """Poses reached by coasting in a trim (paper eq. 5, exact on the circular arc).

    Parameters
    ----------
    body_state : array (3,)
        Trim body state [ẋ m/s, ẏ m/s, ψ̇ rad/s].
    pose : array (..., 3)
        Start pose(s) [X m, Y m, ψ rad].
    times : array (T,)
        Coasting times τ_q [s].

    Returns
    -------
    ndarray (..., T, 3)
        Poses after each coasting time. The body velocity rotates with ψ(t) = ψ0 + ψ̇·t,
        so X(t) = X0 + ∫R(ψ)·[ẋ, ẏ] dt in closed form (a straight line when ψ̇ = 0).
    """
    vx, vy, r = (float(v) for v in np.asarray(body_state, float))
    pose = np.asarray(pose, float)[..., None, :]
    t = np.asarray(times, float)
    psi0 = pose[..., 2]
    psi = psi0 + r * t
    if abs(r) < 1e-12:
        c, s = np.cos(psi0), np.sin(psi0)
        x = pose[..., 0] + (vx * c - vy * s) * t
        y = pose[..., 1] + (vx * s + vy * c) * t
    else:
        ds, dc = np.sin(psi) - np.sin(psi0), np.cos(psi) - np.cos(psi0)
        x = pose[..., 0] + (vx * ds + vy * dc) / r
        y = pose[..., 1] + (-vx * dc + vy * ds) / r
    return np.stack([x, y, psi], axis=-1)
