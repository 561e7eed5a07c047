"""Decoupled equations of motion (paper, eqs. 29-32) and their RK4 integration.

Each rolling axis is a planar two-body system with coordinates ``(q1, q2)``: the sphere's
rolling angle and the pendulum's angle relative to the shell (``(theta, alpha)`` driven by
``tau_x``, ``(phi, beta)`` driven by ``tau_y``). Both model variants share one form, with
``A = (Ms + mp) R^2 + Is``, ``d = mp l^2 + Ip``, ``b = mp R l``, ``c = cos(q2 - q1)`` and
``s = sin(q2 - q1)``::

    M = [[A + d + 2 sigma b c, -(d + sigma b c)], [-(d + sigma b c), d]]
    V = [sigma b s (dq1 - dq2)^2 - mp g l s,  mp g l s]
    Q = [kappa tau, tau]

- ``model="paper"``: ``sigma = +1``, ``kappa = 1`` -- eqs. (31)-(32) with the input forces
  (26)/(28) as printed; only the misprint in ``V11`` (``q1 dq2`` for ``dq1 dq2``) is corrected.
  On the ground ``x = R phi``, ``y = -R theta`` (eqs. 6, 8).
- ``model="rolling"``: ``sigma = -1``, ``kappa = 0`` -- the kinematics of rolling without slip
  (``v = +R dtheta j``) and the motor torque acting between shell and pendulum. On the ground
  ``x = -R phi``, ``y = R theta``.

The kernels below are compiled with numba and work on plain float64 arrays, so the single and
the vector environment run the very same code.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import checks
from .params import SphereParams, as_params

__all__ = [
    "MODELS",
    "GROUND_SIGNS",
    "check_model",
    "model_constants",
    "mass_matrix",
    "bias_vector",
    "generalized_forces",
    "accelerations",
    "energy",
    "rk4_step",
    "max_physics_dt",
    "MAX_POSITION",
    "MAX_RATE",
    "ground_position",
    "ground_velocity",
]

#: The model variants, by name.
MODELS = ("paper", "rolling")

#: Ground frame of each model: ``x = sign_x R phi``, ``y = sign_y R theta`` (eqs. 6, 8 for the
#: printed model; rolling without slip for the corrected one).
GROUND_SIGNS = {"paper": (1.0, -1.0), "rolling": (-1.0, 1.0)}

#: Physical bounds of the state: a rolling angle that puts the robot farther than MAX_POSITION
#: (m) from the origin, or any rate above MAX_RATE (rad/s), is treated like a non-finite state
#: (the integration has blown up; no real robot gets there).
MAX_POSITION = 1.0e3
MAX_RATE = 1.0e4
#: Largest RK4 step as a fraction of the pendulum's period: ``physics_dt <= RK4_STEP_FRACTION /
#: omega_p`` with ``omega_p = sqrt(mp g l / (mp l^2 + Ip))`` (0.020 s for the paper's robot).
#: There the RK4 error over a 20 s paper-circle episode stays below 2e-5 m and 2e-4 rad
#: (against a 0.1 ms reference); at twice the step it is 25 times larger.
RK4_STEP_FRACTION = 0.2

# Layout of the constants vector handed to the kernels.
K_A, K_D, K_B, K_MGL, K_SIGMA, K_KAPPA, K_R, K_GX, K_GY = range(9)
N_CONSTANTS = 9

# Layout of the 8-dimensional state.
THETA, ALPHA, PHI, BETA, DTHETA, DALPHA, DPHI, DBETA = range(8)


def check_model(model: str) -> str:
    """Return ``model`` if it is a known variant, else raise ``ValueError``."""
    return checks.choice(model, "model", MODELS)


def model_constants(params: SphereParams | None = None, model: str = "paper") -> np.ndarray:
    """Pack the constants of one model variant into the vector the kernels take."""
    params = as_params(params)
    check_model(model)
    radius, length, mp = params.radius, params.pendulum_length, params.pendulum_mass
    k = np.empty(N_CONSTANTS)
    k[K_A] = (params.sphere_mass + mp) * radius**2 + params.sphere_inertia
    k[K_D] = mp * length**2 + params.pendulum_inertia
    k[K_B] = mp * radius * length
    k[K_MGL] = mp * params.gravity * length
    paper = model == "paper"
    k[K_SIGMA] = 1.0 if paper else -1.0
    k[K_KAPPA] = 1.0 if paper else 0.0
    k[K_R] = radius
    k[K_GX], k[K_GY] = GROUND_SIGNS[model]  # x = GX R phi, y = GY R theta
    return k


@numba.njit(cache=True, inline="always")
def _axis_accel(q1, q2, w1, w2, tau, k):
    """Accelerations ``(dd q1, dd q2)`` of one axis, by the closed-form 2x2 inverse."""
    c = math.cos(q2 - q1)
    s = math.sin(q2 - q1)
    sbc = k[K_SIGMA] * k[K_B] * c
    m11 = k[K_A] + k[K_D] + 2.0 * sbc
    m12 = -(k[K_D] + sbc)
    m22 = k[K_D]
    rel = w1 - w2
    f1 = k[K_KAPPA] * tau - (k[K_SIGMA] * k[K_B] * s * rel * rel - k[K_MGL] * s)
    f2 = tau - k[K_MGL] * s
    inv_det = 1.0 / (m11 * m22 - m12 * m12)  # = 1 / (A d - b^2 c^2) > 0
    return (m22 * f1 - m12 * f2) * inv_det, (m11 * f2 - m12 * f1) * inv_det


@numba.njit(cache=True, inline="always")
def _axis_rk4(q1, q2, w1, w2, tau, h, n, k):
    """``n`` classical RK4 steps of size ``h`` for one axis, torque held constant."""
    half = 0.5 * h
    sixth = h / 6.0
    for _ in range(n):
        a1, b1 = _axis_accel(q1, q2, w1, w2, tau, k)
        a2, b2 = _axis_accel(q1 + half * w1, q2 + half * w2, w1 + half * a1, w2 + half * b1, tau, k)
        a3, b3 = _axis_accel(
            q1 + half * (w1 + half * a1),
            q2 + half * (w2 + half * b1),
            w1 + half * a2,
            w2 + half * b2,
            tau,
            k,
        )
        a4, b4 = _axis_accel(
            q1 + h * (w1 + half * a2),
            q2 + h * (w2 + half * b2),
            w1 + h * a3,
            w2 + h * b3,
            tau,
            k,
        )
        # velocities at the RK4 stages are w, w + h/2 a1, w + h/2 a2, w + h a3
        q1 = q1 + sixth * (w1 + 2.0 * (w1 + half * a1) + 2.0 * (w1 + half * a2) + (w1 + h * a3))
        q2 = q2 + sixth * (w2 + 2.0 * (w2 + half * b1) + 2.0 * (w2 + half * b2) + (w2 + h * b3))
        w1 = w1 + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        w2 = w2 + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    return q1, q2, w1, w2


@numba.njit(cache=True, inline="always")
def integrate_row(state, out, tau_x, tau_y, h, n, k):
    """Integrate one 8-dimensional state over ``n`` RK4 steps into ``out``; True if finite."""
    th, al, dth, dal = _axis_rk4(
        state[THETA], state[ALPHA], state[DTHETA], state[DALPHA], tau_x, h, n, k
    )
    ph, be, dph, dbe = _axis_rk4(state[PHI], state[BETA], state[DPHI], state[DBETA], tau_y, h, n, k)
    out[THETA] = th
    out[ALPHA] = al
    out[PHI] = ph
    out[BETA] = be
    out[DTHETA] = dth
    out[DALPHA] = dal
    out[DPHI] = dph
    out[DBETA] = dbe
    for j in range(8):
        if not math.isfinite(out[j]):
            return False
    max_angle = MAX_POSITION / k[K_R]
    if abs(out[THETA]) > max_angle or abs(out[PHI]) > max_angle:
        return False
    for j in range(DTHETA, DBETA + 1):
        if abs(out[j]) > MAX_RATE:
            return False
    return True


def max_physics_dt(params: SphereParams | None = None) -> float:
    """The largest ``physics_dt`` (s) the envs accept: ``RK4_STEP_FRACTION / omega_p``."""
    params = as_params(params)
    mp, length = params.pendulum_mass, params.pendulum_length
    omega = math.sqrt(mp * params.gravity * length / (mp * length**2 + params.pendulum_inertia))
    return RK4_STEP_FRACTION / omega


@numba.njit(cache=True)
def _rk4_step(state, torque, h, n, k):
    out = np.empty(8)
    integrate_row(state, out, torque[0], torque[1], h, n, k)
    return out


def rk4_step(
    state: np.ndarray,
    torque: np.ndarray,
    dt: float,
    substeps: int = 1,
    params: SphereParams | None = None,
    model: str = "paper",
) -> np.ndarray:
    """Advance ``state`` by ``substeps`` RK4 steps of ``dt`` with ``torque`` held (zero-order hold).

    Parameters
    ----------
    state : array_like, shape (8,)
        ``(theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)``.
    torque : array_like, shape (2,)
        ``(tau_x, tau_y)`` in N m, not saturated here.
    """
    k = model_constants(params, model)
    return _rk4_step(
        np.asarray(state, dtype=np.float64),
        np.asarray(torque, dtype=np.float64),
        float(dt),
        int(substeps),
        k,
    )


def _axis_parts(q1, q2, w1, w2, k):
    c, s = math.cos(q2 - q1), math.sin(q2 - q1)
    sbc = k[K_SIGMA] * k[K_B] * c
    mass = np.array([[k[K_A] + k[K_D] + 2 * sbc, -(k[K_D] + sbc)], [-(k[K_D] + sbc), k[K_D]]])
    rel = w1 - w2
    bias = np.array([k[K_SIGMA] * k[K_B] * s * rel**2 - k[K_MGL] * s, k[K_MGL] * s])
    return mass, bias


def mass_matrix(q, params: SphereParams | None = None, model: str = "paper") -> np.ndarray:
    """The 4x4 block-diagonal mass matrix ``M(q)`` of eq. (31), q = (theta, alpha, phi, beta)."""
    k = model_constants(params, model)
    q = np.asarray(q, dtype=float)
    out = np.zeros((4, 4))
    out[:2, :2] = _axis_parts(q[0], q[1], 0.0, 0.0, k)[0]
    out[2:, 2:] = _axis_parts(q[2], q[3], 0.0, 0.0, k)[0]
    return out


def bias_vector(q, qd, params: SphereParams | None = None, model: str = "paper") -> np.ndarray:
    """The vector ``V(q, dq)`` of eq. (32) (Coriolis, centrifugal and gravity terms)."""
    k = model_constants(params, model)
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    return np.concatenate(
        [_axis_parts(q[0], q[1], qd[0], qd[1], k)[1], _axis_parts(q[2], q[3], qd[2], qd[3], k)[1]]
    )


def generalized_forces(torque, model: str = "paper") -> np.ndarray:
    """Generalized forces ``Q`` for motor torques ``(tau_x, tau_y)``.

    ``(tau_x, tau_x, tau_y, tau_y)`` for the printed model (eqs. 26, 28); ``(0, tau_x, 0, tau_y)``
    for the rolling model, where the motor acts between shell and pendulum.
    """
    kappa = 1.0 if check_model(model) == "paper" else 0.0
    tx, ty = np.asarray(torque, dtype=float)
    return np.array([kappa * tx, tx, kappa * ty, ty])


def accelerations(state, torque, params: SphereParams | None = None, model: str = "paper"):
    """``dd q`` from ``M dd q + V = Q`` for an 8-dimensional state."""
    state = np.asarray(state, dtype=float)
    q, qd = state[:4], state[4:]
    return np.linalg.solve(
        mass_matrix(q, params, model),
        generalized_forces(torque, model) - bias_vector(q, qd, params, model),
    )


def energy(state, params: SphereParams | None = None, model: str = "paper") -> float:
    """Total energy ``Ek + Ep`` (both axes) with ``Ep = -mp g l cos(q2 - q1)`` per axis."""
    params = as_params(params)
    state = np.asarray(state, dtype=float)
    q, qd = state[:4], state[4:]
    kinetic = 0.5 * qd @ mass_matrix(q, params, model) @ qd
    mgl = params.pendulum_mass * params.gravity * params.pendulum_length
    return float(kinetic - mgl * (math.cos(q[1] - q[0]) + math.cos(q[3] - q[2])))


def ground_position(state, params: SphereParams | None = None, model: str = "paper"):
    """Centre position ``(x, y)`` on the ground in m for a state (or a batch of states)."""
    k = model_constants(params, model)
    state = np.asarray(state, dtype=float)
    return np.stack(
        [k[K_GX] * k[K_R] * state[..., PHI], k[K_GY] * k[K_R] * state[..., THETA]], axis=-1
    )


def ground_velocity(state, params: SphereParams | None = None, model: str = "paper"):
    """Centre velocity ``(vx, vy)`` on the ground in m/s."""
    k = model_constants(params, model)
    state = np.asarray(state, dtype=float)
    return np.stack(
        [k[K_GX] * k[K_R] * state[..., DPHI], k[K_GY] * k[K_R] * state[..., DTHETA]], axis=-1
    )
