"""The tracking task shared by every SphereRoll env: its observation table and its reward.

The observation is written, and the reward computed, by one compiled function,
:func:`observe_and_reward`, from the robot's ground motion and pendulum angles. The decoupled
kernels and the 3D env both call it, so all envs observe and reward alike.

| Index  | Observation                                      | Unit     | Bound |
|--------|--------------------------------------------------|----------|-------|
| 0, 1   | position error, reference - position (x, y)      | m        | 10    |
| 2, 3   | velocity error, reference - velocity (x, y)      | m/s      | 10    |
| 4, 5   | reference acceleration (x, y), feed-forward      | m/s^2    | 10    |
| 6, 7   | sphere centre velocity (x, y)                    | m/s      | 10    |
| 8, 9   | sin, cos of the tau_x pendulum's angle from vertical | -    | 1     |
| 10, 11 | sin, cos of the tau_y pendulum's angle from vertical | -    | 1     |
| 12     | rate of the tau_x pendulum's angle / 10          | 10 rad/s | 10    |
| 13     | rate of the tau_y pendulum's angle / 10          | 10 rad/s | 10    |

Every entry is clipped to its bound (a NaN reads 0).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["Obs", "OBS_DIM", "OBS_HIGH", "RATE_SCALE", "observe_and_reward"]

#: rad/s per observation unit of the pendulum rates.
RATE_SCALE = 10.0

# (name, first index, size, bound): the one table the layout and the bounds come from.
_TABLE = (
    ("POS_ERROR", 0, 2, 10.0),
    ("VEL_ERROR", 2, 2, 10.0),
    ("REF_ACCEL", 4, 2, 10.0),
    ("VELOCITY", 6, 2, 10.0),
    ("SIN_ALPHA_REL", 8, 1, 1.0),
    ("COS_ALPHA_REL", 9, 1, 1.0),
    ("SIN_BETA_REL", 10, 1, 1.0),
    ("COS_BETA_REL", 11, 1, 1.0),
    ("RATE_ALPHA_REL", 12, 1, 10.0),
    ("RATE_BETA_REL", 13, 1, 10.0),
)

OBS_DIM = sum(size for _, _, size, _ in _TABLE)
OBS_HIGH = np.concatenate([np.full(size, bound) for _, _, size, bound in _TABLE]).astype(np.float32)


class Obs:
    """Named indices of the observation vector (the table in :mod:`sphere_env.observation_reward`).

    ``POS_ERROR``, ``VEL_ERROR``, ``REF_ACCEL`` and ``VELOCITY`` are ``(x, y)`` slices;
    ``*_ALPHA_REL`` belong to the tau_x pendulum (``alpha - theta`` in the decoupled model),
    ``*_BETA_REL`` to the tau_y pendulum (``beta - phi``); the rates are divided by
    ``RATE_SCALE``.
    """

    POS_ERROR: slice
    VEL_ERROR: slice
    REF_ACCEL: slice
    VELOCITY: slice
    SIN_ALPHA_REL: int
    COS_ALPHA_REL: int
    SIN_BETA_REL: int
    COS_BETA_REL: int
    RATE_ALPHA_REL: int
    RATE_BETA_REL: int
    RATE_SCALE = RATE_SCALE
    DIM = OBS_DIM


for _name, _start, _size, _ in _TABLE:
    setattr(Obs, _name, slice(_start, _start + _size) if _size > 1 else _start)

_HIGH = tuple(float(b) for b in OBS_HIGH)  # a global tuple: compile-time constants


@numba.njit(cache=True, inline="always")
def _clip(x, hi):
    if x > hi:
        return hi
    if x < -hi:
        return -hi
    if x != x:  # NaN never leaves the kernel
        return 0.0
    return x


@numba.njit(cache=True, inline="always")
def observe_and_reward(ref, px, py, vx, vy, ang_x, ang_y, rate_x, rate_y, act_sq, weights, dt, obs):
    """Write the observation row ``obs`` and return ``(tracking_error, reward)``.

    Parameters
    ----------
    ref : array (6,)
        Reference ``(px, py, vx, vy, ax, ay)`` at this instant.
    px, py, vx, vy : float
        The sphere centre's ground position (m) and velocity (m/s).
    ang_x, ang_y, rate_x, rate_y : float
        The tau_x and tau_y pendulums' angles from the downward vertical (rad) and their rates
        (rad/s).
    act_sq : float
        Squared norm of the saturated normalized action held over the last period.
    weights : array (2,)
        ``(error_weight, effort_weight)``.
    dt : float
        The control period (s).

    Returns
    -------
    (float, float)
        The tracking error ``|p_ref - p|`` (m) and the reward
        ``-dt (error_weight |p_ref - p| + effort_weight |a|^2)``.
    """
    ex = ref[0] - px
    ey = ref[1] - py
    obs[0] = _clip(ex, _HIGH[0])
    obs[1] = _clip(ey, _HIGH[1])
    obs[2] = _clip(ref[2] - vx, _HIGH[2])
    obs[3] = _clip(ref[3] - vy, _HIGH[3])
    obs[4] = _clip(ref[4], _HIGH[4])
    obs[5] = _clip(ref[5], _HIGH[5])
    obs[6] = _clip(vx, _HIGH[6])
    obs[7] = _clip(vy, _HIGH[7])
    obs[8] = _clip(math.sin(ang_x), _HIGH[8])
    obs[9] = _clip(math.cos(ang_x), _HIGH[9])
    obs[10] = _clip(math.sin(ang_y), _HIGH[10])
    obs[11] = _clip(math.cos(ang_y), _HIGH[11])
    obs[12] = _clip(rate_x / RATE_SCALE, _HIGH[12])
    obs[13] = _clip(rate_y / RATE_SCALE, _HIGH[13])
    error = math.sqrt(ex * ex + ey * ey)
    return error, -dt * (weights[0] * error + weights[1] * act_sq)
