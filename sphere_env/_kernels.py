"""Compiled step and observation kernels shared by the single and the vector environment.

Every env keeps its whole episode state in two arrays batched over environments (a single
env is a batch of one), so both envs run exactly the same arithmetic:

- ``rows`` (float64, ``(n, WIDTH)``): the columns named below (state, path, reference, time,
  observation, reward, position and error, torque);
- ``flags`` (bool, ``(n, 3)``): ``ACTIVE`` (step this env), ``CUSTOM`` (its reference is
  written by Python, not computed from a built-in path), ``FINITE`` (the last step stayed
  finite);

and the constants in ``consts`` (:func:`kernel_constants`, one row per env: domain
randomization gives each env its own plant). ``step_serial`` and
``step_parallel`` differ only in the loop.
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
    N_CONSTANTS,
    PHI,
    THETA,
    integrate_row,
)
from .observation_reward import OBS_DIM, observe_and_reward
from .trajectories import N_PATH_PARAMS

# Columns of ``rows``.
STATE0, PATH0, REF0 = 0, 8, 8 + N_PATH_PARAMS
T_NEXT = REF0 + 6
OBS0 = T_NEXT + 1
REWARD = OBS0 + OBS_DIM
POS_X, POS_Y, ERROR = REWARD + 1, REWARD + 2, REWARD + 3
TORQUE0 = ERROR + 1
WIDTH = TORQUE0 + 2
STATE = slice(STATE0, STATE0 + 8)
PATH = slice(PATH0, PATH0 + N_PATH_PARAMS)
REF = slice(REF0, REF0 + 6)
OBS = slice(OBS0, OBS0 + OBS_DIM)
POSITION = slice(POS_X, POS_Y + 1)
TORQUE = slice(TORQUE0, TORQUE0 + 2)

# Columns of ``flags``.
ACTIVE, CUSTOM, FINITE = 0, 1, 2

# ``consts``: the model constants (``dynamics.model_constants``), then these.
C_H, C_N, C_MAX_TORQUE = N_CONSTANTS, N_CONSTANTS + 1, N_CONSTANTS + 2
C_DIST_X, C_DIST_Y, C_W_ERROR, C_W_EFFORT = range(N_CONSTANTS + 3, N_CONSTANTS + 7)


def buffers(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Fresh ``(rows, flags)`` for ``n`` envs, all active and finite."""
    flags = np.zeros((n, 3), dtype=np.bool_)
    flags[:, ACTIVE] = True
    flags[:, FINITE] = True
    return np.zeros((n, WIDTH)), flags


def kernel_constants(model_consts: np.ndarray, config) -> np.ndarray:
    """``consts`` for the kernels: the model's constants and an env's :class:`EnvConfig`."""
    extra = (
        config.physics_dt,
        config.substeps,
        config.params.max_torque,
        *config.disturbance_torque,
        config.error_weight,
        config.effort_weight,
    )
    return np.concatenate([model_consts, np.asarray(extra, dtype=np.float64)])


@numba.njit(cache=True, inline="always")
def _path_row(row):
    t = row[T_NEXT]
    ang = row[PATH0 + 5] * t + row[PATH0 + 6]
    c = math.cos(ang)
    s = math.sin(ang)
    r = row[PATH0 + 4]
    w = row[PATH0 + 5]
    row[REF0] = row[PATH0] + row[PATH0 + 2] * t + r * c
    row[REF0 + 1] = row[PATH0 + 1] + row[PATH0 + 3] * t + r * s
    row[REF0 + 2] = row[PATH0 + 2] - r * w * s
    row[REF0 + 3] = row[PATH0 + 3] + r * w * c
    row[REF0 + 4] = -r * w * w * c
    row[REF0 + 5] = -r * w * w * s


@numba.njit(cache=True, inline="always")
def _observe_row(row, act_sq, k):
    """Observation, reward, position and error of one row from its state and reference."""
    gr_x = k[K_GX] * k[K_R]
    gr_y = k[K_GY] * k[K_R]
    px = gr_x * row[STATE0 + PHI]
    py = gr_y * row[STATE0 + THETA]
    error, reward = observe_and_reward(
        row[REF0 : REF0 + 6],
        px,
        py,
        gr_x * row[STATE0 + DPHI],
        gr_y * row[STATE0 + DTHETA],
        row[STATE0 + ALPHA] - row[STATE0 + THETA],  # pendulum angles from the vertical
        row[STATE0 + BETA] - row[STATE0 + PHI],
        row[STATE0 + DALPHA] - row[STATE0 + DTHETA],
        row[STATE0 + DBETA] - row[STATE0 + DPHI],
        act_sq,
        k[C_W_ERROR : C_W_EFFORT + 1],
        k[C_H] * k[C_N],
        row[OBS0 : OBS0 + OBS_DIM],
    )
    row[POS_X] = px
    row[POS_Y] = py
    row[ERROR] = error
    return reward


@numba.njit(cache=True, inline="always")
def _step_row(row, flag, action, k, scratch):
    if not flag[ACTIVE]:
        return
    ax = min(max(action[0], -1.0), 1.0)  # the paper's torque saturation
    ay = min(max(action[1], -1.0), 1.0)
    max_torque = k[C_MAX_TORQUE]
    row[TORQUE0] = ax * max_torque
    row[TORQUE0 + 1] = ay * max_torque
    ok = integrate_row(
        row[STATE0 : STATE0 + 8],
        scratch,
        row[TORQUE0] + k[C_DIST_X],
        row[TORQUE0 + 1] + k[C_DIST_Y],
        k[C_H],
        int(k[C_N]),
        k,
    )
    flag[FINITE] = ok
    if ok:
        for j in range(8):
            row[STATE0 + j] = scratch[j]
    if not flag[CUSTOM]:
        _path_row(row)
    # return ~ -(integral of error + effort) over the control period
    row[REWARD] = _observe_row(row, ax * ax + ay * ay, k)


@numba.njit(cache=True)
def _first_nonfinite(actions, flags):
    for i in range(actions.shape[0]):
        if flags[i, ACTIVE] and not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return i
    return -1


@numba.njit(cache=True)
def step_serial(rows, flags, actions, consts):
    """Step every active env; returns the index of a non-finite action (nothing changed) or -1."""
    bad = _first_nonfinite(actions, flags)
    if bad >= 0:
        return bad
    scratch = np.empty(8)
    for i in range(rows.shape[0]):
        _step_row(rows[i], flags[i], actions[i], consts[i], scratch)
    return -1


@numba.njit(cache=True, parallel=True)
def step_parallel(rows, flags, actions, consts):
    """Like :func:`step_serial`, the envs spread over threads."""
    bad = _first_nonfinite(actions, flags)
    if bad >= 0:
        return bad
    for i in numba.prange(rows.shape[0]):
        scratch = np.empty(8)
        _step_row(rows[i], flags[i], actions[i], consts[i], scratch)
    return -1


@numba.njit(cache=True)
def observe(rows, flags, select, consts):
    """Observations of the selected envs at their time ``T_NEXT`` (custom references given)."""
    for i in range(rows.shape[0]):
        if select[i]:
            if not flags[i, CUSTOM]:
                _path_row(rows[i])
            _observe_row(rows[i], 0.0, consts[i])
