"""The best open-loop torques for one episode: a lower bound on every policy's tracking error.

:func:`optimal_tracking` solves, for one episode of a decoupled SphereRoll env, the trajectory
optimization the benchmark's RMS error asks for::

    minimize    sum_{k=0..N} |p_k - r_k|^2            (p: position, r: reference at t_k = k dt)
    subject to  x_{k+1} = F(x_k, tau_k)                 (the env's RK4 substeps, torque held)
                |tau_k| <= tau_max,   x_0 = the env's start state

on the env's own nonlinear model (eqs. 29-32 in its variant) and integrator: ``F`` is
``control_dt / physics_dt`` classical RK4 steps, as in the env. The two decoupled axes share
no variable and the squared error is the sum of the two axes' squared errors, so each axis is
its own problem. Each is transcribed by multiple shooting at the control period and solved with
CasADi and IPOPT, warm-started from the classical policies' closed-loop episodes (states and
torques of the tuned LQR, the MPC and the LQR); the best IPOPT result per axis is kept, or a
policy's own torques where none beats them, so the result is never worse than any of those
policies. The problem is not convex, so this is the best local optimum found, not a proven
global one.

The bound holds for open-loop torque sequences on the nominal plant, which is every causal
policy's reach too: no policy can beat it on the same episode.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

__all__ = ["optimal_tracking", "WARM_START_POLICIES"]

#: The policies whose closed-loop torques are tried as the warm start (the best is kept).
WARM_START_POLICIES = ("LQR-tuned", "MPC", "LQR")
# (rolling angle, pendulum angle, their rates) of each axis in the env's 8-vector, its action
# column and the ground coordinate it moves: axis 0 (theta, alpha) -> y, axis 1 (phi, beta) -> x.
_AXES = (((0, 1, 4, 5), 0, 1), ((2, 3, 6, 7), 1, 0))


def _rms(position, reference) -> float:
    return float(np.sqrt(np.mean(np.sum((position - reference) ** 2, axis=1))))


def _step_function(k: np.ndarray, h: float, n: int):
    """CasADi ``F(x, tau)``: ``n`` RK4 steps of ``h`` of one axis, ``x = (q1, q2, w1, w2)``."""
    import casadi as ca

    from sphere_env.dynamics import K_A, K_B, K_D, K_KAPPA, K_MGL, K_SIGMA

    def rhs(x, tau):
        q1, q2, w1, w2 = x[0], x[1], x[2], x[3]
        c, s = ca.cos(q2 - q1), ca.sin(q2 - q1)
        sbc = k[K_SIGMA] * k[K_B] * c
        m11, m12, m22 = k[K_A] + k[K_D] + 2.0 * sbc, -(k[K_D] + sbc), k[K_D]
        rel = w1 - w2
        f1 = k[K_KAPPA] * tau - (k[K_SIGMA] * k[K_B] * s * rel * rel - k[K_MGL] * s)
        f2 = tau - k[K_MGL] * s
        det = m11 * m22 - m12 * m12
        return ca.vertcat(w1, w2, (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det)

    x = ca.SX.sym("x", 4)
    tau = ca.SX.sym("tau")
    xs = x
    for _ in range(n):
        k1 = rhs(xs, tau)
        k2 = rhs(xs + 0.5 * h * k1, tau)
        k3 = rhs(xs + 0.5 * h * k2, tau)
        k4 = rhs(xs + h * k3, tau)
        xs = xs + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return ca.Function("F", [x, tau], [xs])


def _ground_scale(k: np.ndarray, ground: int) -> float:
    """``ground = scale * rolling angle`` for ground coordinate 0 (x, phi) or 1 (y, theta)."""
    from sphere_env.dynamics import K_GX, K_GY, K_R

    return float((k[K_GX] if ground == 0 else k[K_GY]) * k[K_R])


def _axis_states(step, x0: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """One axis's states ``(4, N)`` after each of the torques ``(N,)`` from ``x0`` (4,)."""
    return np.asarray(step.mapaccum(len(torque))(x0, torque.reshape(1, -1)))


def _simulate(step, x0: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """States ``(N + 1, 8)`` from ``x0`` under ``torque`` (N, 2), by the CasADi step."""
    states = np.empty((len(torque) + 1, 8))
    states[0] = x0
    for cols, act_col, _ in _AXES:
        states[1:, list(cols)] = _axis_states(step, x0[list(cols)], torque[:, act_col]).T
    return states


def _positions(k: np.ndarray, state: np.ndarray) -> np.ndarray:
    """Ground positions ``(x, y)`` of states ``(N, 8)``: x from phi, y from theta."""
    return np.stack([_ground_scale(k, 0) * state[:, 2], _ground_scale(k, 1) * state[:, 0]], 1)


def _solve_axis(step, x0, ref, scale, limit, warm_x, warm_u, max_iter, tol):
    """Multiple shooting for one axis: ``(torques, ipopt status)``."""
    import casadi as ca

    n = len(warm_u)
    opti = ca.Opti()
    x = opti.variable(4, n + 1)
    u = opti.variable(1, n)
    opti.subject_to(x[:, 0] == x0)
    opti.subject_to(x[:, 1:] == step.map(n)(x[:, :-1], u))
    opti.subject_to(opti.bounded(-limit, u, limit))
    err = scale * x[0, :] - ref.reshape(1, -1)
    # Scaled so that the cost is the mean squared error in cm^2, of order 1.
    opti.minimize(1e4 * ca.sumsqr(err) / (n + 1))
    opti.set_initial(x, warm_x.T)
    opti.set_initial(u, warm_u.reshape(1, -1))
    opti.solver(
        "ipopt",
        {"print_time": False},
        {"print_level": 0, "max_iter": max_iter, "tol": tol, "sb": "yes"},
    )
    try:
        sol = opti.solve()
        return np.asarray(sol.value(u)).reshape(-1), opti.stats()["return_status"]
    except RuntimeError:  # not converged: take the last iterate, checked below
        return np.asarray(opti.debug.value(u)).reshape(-1), opti.stats()["return_status"]


def optimal_tracking(
    env_id: str,
    trajectory,
    control_dt: float,
    episode_time: float,
    params=None,
    *,
    seed: int | None = 0,
    max_iter: int = 300,
    tol: float = 1e-8,
    starts: int = 3,
) -> dict[str, Any]:
    """The torque sequence with the least RMS tracking error over one episode.

    Parameters
    ----------
    env_id : {"SphereRoll-v0", "SphereRoll-v1"}
        The decoupled env whose model, integrator and start state are used.
    trajectory : str or Trajectory or callable
        Anything the env's ``task`` accepts: a built-in task name (a random instance drawn at
        ``reset(seed=seed)``), a trajectory object or a plain callable
        ``t -> (position, velocity, acceleration)``.
    control_dt, episode_time : float
        As the env takes them (s).
    params : SphereParams or dict or None
        The robot (default: the paper's).
    seed : int or None
        The reset seed (it only matters for random tasks).
    max_iter, tol : int, float
        IPOPT's iteration limit and tolerance.
    starts : int
        IPOPT runs per axis, from the torques of the ``starts`` best policies (1 to 3). The
        problem is not convex: different starts can end in different local optima (on the
        printed model's steps noticeably apart), and the best is kept.

    Returns
    -------
    dict
        ``actions`` (N, 2): normalized ``(tau_x, tau_y)`` per control step, in [-1, 1], to
        replay in ``gym.make(env_id, task=trajectory, control_dt=control_dt,
        episode_time=episode_time, params=params)`` from ``reset(seed=seed)``; ``rms`` (m): the
        RMS error at the control instants (t = 0 included) of those actions on the env's model;
        ``max_error`` (m); ``position``, ``reference`` (N + 1, 2) and ``state`` (N + 1, 8);
        ``warm_start`` (per axis, the policy whose torques the kept solution started from) and
        ``warm_start_rms`` (the best policy's RMS); ``policy_rms`` (every tried policy's);
        ``status`` (per axis, IPOPT's return status of the kept solution, or ``"warm start"``
        where no IPOPT run beat the policy's own torques); ``wall_time_s``.
    """
    import gymnasium as gym

    import sphere_env  # noqa: F401  (registers the ids)
    from sphere_env.dynamics import model_constants
    from sphere_env.rollout import rollout

    from .catalog import make_controller

    if env_id not in ("SphereRoll-v0", "SphereRoll-v1"):
        raise ValueError(
            f"env_id must be one of ('SphereRoll-v0', 'SphereRoll-v1'), got {env_id!r}"
        )
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    if isinstance(starts, bool) or starts not in (1, 2, 3):
        raise ValueError(f"starts must be 1, 2 or 3, got {starts!r}")
    start = time.perf_counter()
    kwargs = {} if params is None else {"params": params}
    env = gym.make(
        env_id, task=trajectory, control_dt=control_dt, episode_time=episode_time, **kwargs
    )
    base = env.unwrapped
    model, limit = base.model, base.params.max_torque
    k = model_constants(base.params, model)

    # Warm starts: the closed-loop episodes of the classical policies, best first.
    policies = {
        name: make_controller(name, env_id, base.control_dt, params=base.params)
        for name in WARM_START_POLICIES
    }
    tries = {
        name: rollout(env, policy, seed=seed, attributes=("state",))
        for name, policy in policies.items()
        if policy is not None  # the tuned LQR exists at its tuned periods only
    }
    scores = {name: _rms(ep["position"], ep["reference"]) for name, ep in tries.items()}
    ranked = sorted((n for n in scores if math.isfinite(scores[n])), key=scores.get)
    if not ranked:
        raise ValueError("no classical policy gives a finite episode to start from")
    reference = tries[ranked[0]]["reference"]
    if not np.all(np.isfinite(reference)):
        raise ValueError("trajectory must give finite positions over the episode")

    step = _step_function(k, base.physics_dt, base.substeps)
    x0 = tries[ranked[0]]["state"][0]
    torque = np.zeros((len(tries[ranked[0]]["torque"]), 2))
    status, started_from = [], []
    for cols, act_col, ground in _AXES:
        cols = list(cols)
        scale = _ground_scale(k, ground)

        def sse(u, cols=cols, ground=ground, scale=scale):
            """Squared error of this axis under torques ``u``, on the optimizer's model."""
            q1 = np.concatenate([[x0[cols[0]]], _axis_states(step, x0[cols], u)[0]])
            return float(np.sum((scale * q1 - reference[:, ground]) ** 2))

        # Each warm start's own torques are candidates too: never worse than any policy.
        best = min(
            ((sse(tries[n]["torque"][:, act_col]), tries[n]["torque"][:, act_col], n, "warm start")
             for n in ranked),
            key=lambda c: c[0],
        )  # fmt: skip
        for name in ranked[:starts]:
            warm = tries[name]
            u, st = _solve_axis(
                step,
                x0[cols],
                reference[:, ground],
                scale,
                limit,
                warm["state"][:, cols],
                warm["torque"][:, act_col],
                max_iter,
                tol,
            )
            u = np.clip(u, -limit, limit)
            if np.all(np.isfinite(u)):
                value = sse(u)
                if math.isfinite(value) and value < best[0]:
                    best = (value, u, name, st)
        torque[:, act_col] = best[1]
        started_from.append(best[2])
        status.append(best[3])
    actions = np.clip(torque / limit, -1.0, 1.0)
    # The error of the result on the optimizer's own model (not a replay in the env).
    state = _simulate(step, x0, actions * limit)
    position = _positions(k, state)
    rms = _rms(position, reference)
    env.close()
    err = np.linalg.norm(position - reference, axis=1)
    return {
        "actions": actions,
        "rms": rms,
        "max_error": float(err.max()),
        "position": position,
        "reference": reference,
        "state": state,
        "torque": actions * limit,
        "warm_start": started_from,
        "warm_start_rms": scores[ranked[0]],
        "policy_rms": scores,
        "status": status,
        "wall_time_s": time.perf_counter() - start,
    }
