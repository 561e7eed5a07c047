"""Analysis of turning motion (paper, Sec. III.B)."""

from __future__ import annotations

import numpy as np

from .params import SphereParams, as_params

__all__ = ["radius_of_curvature"]


def radius_of_curvature(theta_dot, beta, params: SphereParams | None = None) -> np.ndarray:
    """Radius of curvature ``e`` of a turn, eq. (39).

    ``e = R dtheta^2 [Is - mp R l cos(beta) + R^2 (Ms + mp)] / (mp g l sin(beta))``

    It solves the torque balance of eqs. (35) and (38) for ``phi = 0`` and a turning rate
    ``Omega = R dtheta / e``, with the gyroscopic term as ``+Is Omega dtheta`` (the line just before
    (39) prints it with a minus sign, which (39) itself does not follow).

    Parameters
    ----------
    theta_dot : array_like
        Rolling speed of the driving motion, rad/s.
    beta : array_like
        Sideways tilt of the pendulum, rad; broadcast against ``theta_dot``.
    params : SphereParams, optional

    Returns
    -------
    ndarray
        ``e`` in m; ``inf`` where ``sin(beta) = 0`` (straight rolling, no turn). Negative for a
        negative ``beta`` (a turn the other way).
    """
    p = as_params(params)
    theta_dot = np.asarray(theta_dot, dtype=float)
    beta = np.asarray(beta, dtype=float)
    if not (np.all(np.isfinite(theta_dot)) and np.all(np.isfinite(beta))):
        raise ValueError("theta_dot and beta must be finite")
    r, m, length = p.radius, p.pendulum_mass, p.pendulum_length
    num = (
        r
        * theta_dot**2
        * (p.sphere_inertia - m * r * length * np.cos(beta) + r**2 * (p.sphere_mass + m))
    )
    den = m * p.gravity * length * np.sin(beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(den == 0.0, np.inf, num / np.where(den == 0.0, 1.0, den))
    return e[()] if e.ndim == 0 else e
