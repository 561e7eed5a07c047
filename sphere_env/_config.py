"""Argument checks shared by the single and the vector environment."""

from __future__ import annotations

import math

import numpy as np

from .trajectories import Circle

# Default episode length per task, s.
DEFAULT_EPISODE_TIME = {"step": 10.0, "line": 10.0, "circle": 20.0}
CUSTOM_EPISODE_TIME = 10.0


def positive_time(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a time in (0, inf) s, got {value!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a time in (0, inf) s, got {value!r}")
    return value


def substeps(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control step; ``control_dt`` must be a whole multiple of ``physics_dt``."""
    ratio = control_dt / physics_dt
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(
            f"control_dt must be a whole multiple (>= 1) of physics_dt={physics_dt} s, "
            f"got control_dt={control_dt} s (ratio {ratio:.12g})"
        )
    return n


def episode_steps(episode_time, task, control_dt: float) -> tuple[float, int]:
    """Episode length in s and in control steps (rounded up, so at least ``episode_time``)."""
    if episode_time is None:
        if isinstance(task, str):
            episode_time = DEFAULT_EPISODE_TIME[task]
        elif isinstance(task, Circle):
            episode_time = DEFAULT_EPISODE_TIME["circle"]
        else:
            episode_time = CUSTOM_EPISODE_TIME
    episode_time = positive_time(episode_time, "episode_time")
    return episode_time, max(1, math.ceil(episode_time / control_dt - 1e-9))


def nonnegative(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be in [0, inf), got {value!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be in [0, inf), got {value!r}")
    return value


def torque_pair(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite length-2 vector (N m), got {value!r}")
    return arr


def initial_state(value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"initial_state must be 8 finite numbers, got {value!r}") from None
    if arr.shape != (8,) or not np.all(np.isfinite(arr)):
        raise ValueError(
            "initial_state must be 8 finite numbers (theta, alpha, phi, beta, dtheta, dalpha, "
            f"dphi, dbeta), got shape {arr.shape}"
        )
    return arr.copy()


def configure(env, *, task, control_dt, physics_dt, episode_time, params, error_weight,
              effort_weight, disturbance_torque, observation_noise) -> None:
    """Check the arguments every SphereRoll env shares and set them as ``env``'s attributes.

    Sets ``task``, ``params``, ``control_dt``, ``physics_dt``, ``substeps``, ``episode_time``,
    ``max_steps``, ``weights`` (error, effort), ``disturbance_torque`` and
    ``observation_noise``; raises ``ValueError`` before setting anything if one is bad.
    """
    from .params import as_params
    from .trajectories import as_trajectory

    task = as_trajectory(task)
    params = as_params(params)
    control_dt = positive_time(control_dt, "control_dt")
    physics_dt = positive_time(physics_dt, "physics_dt")
    n_sub = substeps(control_dt, physics_dt)
    episode_time, max_steps = episode_steps(episode_time, task, control_dt)
    weights = np.array(
        [nonnegative(error_weight, "error_weight"), nonnegative(effort_weight, "effort_weight")]
    )
    disturbance_torque = torque_pair(disturbance_torque, "disturbance_torque")
    observation_noise = nonnegative(observation_noise, "observation_noise")
    env.task, env.params = task, params
    env.control_dt, env.physics_dt, env.substeps = control_dt, physics_dt, n_sub
    env.episode_time, env.max_steps = episode_time, max_steps
    env.weights = weights
    env.disturbance_torque, env.observation_noise = disturbance_torque, observation_noise


def reset_options(options, known=("trajectory", "initial_state")) -> dict:
    """Check ``reset``'s options: only the ``known`` keys are accepted."""
    options = {} if options is None else dict(options)
    unknown = set(options) - set(known)
    if unknown:
        raise ValueError(f"options may hold {list(known)}, got {sorted(unknown)}")
    return options


def render_mode(value, allowed) -> str | None:
    """Return ``value`` if it is ``None`` or one of ``allowed``, else raise ``ValueError``."""
    if value is not None and value not in allowed:
        raise ValueError(f"render_mode must be one of {list(allowed)} or None, got {value!r}")
    return value


def noisy_observation(obs: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    """``obs`` as float32, with Gaussian noise of ``std`` added and clipped to the bounds."""
    if std > 0.0:
        from ._kernels import OBS_HIGH

        obs = np.clip(obs + std * rng.standard_normal(obs.shape), -OBS_HIGH, OBS_HIGH)
    return obs.astype(np.float32)
