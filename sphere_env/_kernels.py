"""Compiled step and observation kernels shared by the single and the vector environment.

All arrays are batched over environments (a single env is a batch of one), so both envs run
exactly the same arithmetic. ``step_serial`` and ``step_parallel`` differ only in the loop.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .dynamics import (
    ALPHA,
    BETA,
    DALPHA,
    DBETA,
    DPHI,
    DTHETA,
    K_GX,
    K_GY,
    K_R,
    PHI,
    THETA,
    integrate_row,
)

# Observation layout (see SphereRollEnv's docstring).
OBS_DIM = 14
RATE_SCALE = 10.0  # rad/s per observation unit for the pendulum rates
OBS_HIGH = np.array([10.0] * 8 + [1.0] * 4 + [10.0] * 2, dtype=np.float32)

# aux columns: x, y, tracking error (m)
AUX_DIM = 3


@numba.njit(cache=True, inline="always")
def _path_row(pp, t, ref):
    ang = pp[5] * t + pp[6]
    c = math.cos(ang)
    s = math.sin(ang)
    r = pp[4]
    w = pp[5]
    ref[0] = pp[0] + pp[2] * t + r * c
    ref[1] = pp[1] + pp[3] * t + r * s
    ref[2] = pp[2] - r * w * s
    ref[3] = pp[3] + r * w * c
    ref[4] = -r * w * w * c
    ref[5] = -r * w * w * s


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
def _observe_row(state, ref, k, obs, aux):
    gr_x = k[K_GX] * k[K_R]
    gr_y = k[K_GY] * k[K_R]
    px = gr_x * state[PHI]
    py = gr_y * state[THETA]
    vx = gr_x * state[DPHI]
    vy = gr_y * state[DTHETA]
    ex = ref[0] - px
    ey = ref[1] - py
    d_x = state[ALPHA] - state[THETA]  # pendulum angle from vertical, theta axis
    d_y = state[BETA] - state[PHI]
    obs[0] = _clip(ex, 10.0)
    obs[1] = _clip(ey, 10.0)
    obs[2] = _clip(ref[2] - vx, 10.0)
    obs[3] = _clip(ref[3] - vy, 10.0)
    obs[4] = _clip(ref[4], 10.0)
    obs[5] = _clip(ref[5], 10.0)
    obs[6] = _clip(vx, 10.0)
    obs[7] = _clip(vy, 10.0)
    obs[8] = _clip(math.sin(d_x), 1.0)
    obs[9] = _clip(math.cos(d_x), 1.0)
    obs[10] = _clip(math.sin(d_y), 1.0)
    obs[11] = _clip(math.cos(d_y), 1.0)
    obs[12] = _clip((state[DALPHA] - state[DTHETA]) / RATE_SCALE, 10.0)
    obs[13] = _clip((state[DBETA] - state[DPHI]) / RATE_SCALE, 10.0)
    aux[0] = px
    aux[1] = py
    aux[2] = math.sqrt(ex * ex + ey * ey)


@numba.njit(cache=True, inline="always")
def _step_row(i, states, actions, active, k, h, n, max_torque, disturbance, paths, custom,
              refs, t_next, obs, rewards, aux, torques, finite, weights, scratch):
    if not active[i]:
        return
    ax = min(max(actions[i, 0], -1.0), 1.0)  # the paper's torque saturation
    ay = min(max(actions[i, 1], -1.0), 1.0)
    torques[i, 0] = ax * max_torque
    torques[i, 1] = ay * max_torque
    ok = integrate_row(
        states[i], scratch, torques[i, 0] + disturbance[0], torques[i, 1] + disturbance[1],
        h, n, k,
    )
    finite[i] = ok
    if ok:
        for j in range(8):
            states[i, j] = scratch[j]
    if not custom[i]:
        _path_row(paths[i], t_next[i], refs[i])
    _observe_row(states[i], refs[i], k, obs[i], aux[i])
    # return ~ -(integral of error + effort) over the control period
    rewards[i] = -h * n * (weights[0] * aux[i, 2] + weights[1] * (ax * ax + ay * ay))


@numba.njit(cache=True)
def _first_nonfinite(actions, active):
    for i in range(actions.shape[0]):
        if active[i] and not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return i
    return -1


@numba.njit(cache=True)
def step_serial(states, actions, active, k, h, n, max_torque, disturbance, paths, custom,
                refs, t_next, obs, rewards, aux, torques, finite, weights):
    """Step every active env; returns the index of a non-finite action (nothing changed) or -1."""
    bad = _first_nonfinite(actions, active)
    if bad >= 0:
        return bad
    scratch = np.empty(8)
    for i in range(states.shape[0]):
        _step_row(i, states, actions, active, k, h, n, max_torque, disturbance, paths, custom,
                  refs, t_next, obs, rewards, aux, torques, finite, weights, scratch)
    return -1


@numba.njit(cache=True, parallel=True)
def step_parallel(states, actions, active, k, h, n, max_torque, disturbance, paths, custom,
                  refs, t_next, obs, rewards, aux, torques, finite, weights):
    """Like :func:`step_serial`, the envs spread over threads."""
    bad = _first_nonfinite(actions, active)
    if bad >= 0:
        return bad
    for i in numba.prange(states.shape[0]):
        scratch = np.empty(8)
        _step_row(i, states, actions, active, k, h, n, max_torque, disturbance, paths, custom,
                  refs, t_next, obs, rewards, aux, torques, finite, weights, scratch)
    return -1


@numba.njit(cache=True)
def observe(states, select, k, paths, custom, refs, t, obs, aux):
    """Observations of the selected envs at time ``t`` (references of custom paths given)."""
    for i in range(states.shape[0]):
        if select[i]:
            if not custom[i]:
                _path_row(paths[i], t[i], refs[i])
            _observe_row(states[i], refs[i], k, obs[i], aux[i])
