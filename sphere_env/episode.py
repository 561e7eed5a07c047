"""What every SphereRoll env does at reset: check the options, pick the path, place the robot."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import checks
from .dynamics import K_GX, K_GY, K_R, model_constants
from .observation_reward import OBS_HIGH
from .trajectories import Trajectory, as_trajectory, evaluate, sample_task

__all__ = [
    "check_reset_options",
    "check_initial_state",
    "episode_setup",
    "reset_episode",
    "noisy_observation",
    "randomized_plant",
    "vector_reset_arguments",
]

RESET_OPTIONS = ("trajectory", "initial_state")


def check_reset_options(options, known=RESET_OPTIONS) -> dict:
    """Check ``reset``'s options: only the ``known`` keys are accepted."""
    options = {} if options is None else dict(options)
    unknown = set(options) - set(known)
    if unknown:
        raise ValueError(f"options may hold {list(known)}, got {sorted(unknown)}")
    return options


def check_initial_state(value) -> np.ndarray:
    """A copy of ``value`` as the 8-vector ``(theta, alpha, phi, beta, dtheta, ...)``."""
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


def reset_episode(task, options, rng: np.random.Generator, k: np.ndarray):
    """Check a single env's reset ``options`` and set up its episode (:func:`episode_setup`)."""
    options = check_reset_options(options)
    return episode_setup(task, options.get("trajectory"), options.get("initial_state"), rng, k)


def episode_setup(task, trajectory, initial_state, rng: np.random.Generator, k: np.ndarray):
    """The path and start state of one episode.

    Returns ``(traj, state, path_params, custom)``: ``path_params`` is the 7-vector of a
    built-in path (zeros for a custom callable, ``custom`` then True).
    """
    if trajectory is not None:
        traj = as_trajectory(trajectory)
        if isinstance(traj, str):
            traj = sample_task(traj, rng)
    elif isinstance(task, str):
        traj = sample_task(task, rng)
    else:
        traj = task
    custom = not isinstance(traj, Trajectory)
    path_params = np.zeros(7) if custom else traj.path_params
    if initial_state is not None:
        state = check_initial_state(initial_state)
    else:
        start = getattr(traj, "initial_position", None)
        if start is None:
            start = evaluate(traj, 0.0)[:2]
        start = checks.vec2(start, "trajectory initial_position")
        theta = start[1] / (k[K_GY] * k[K_R])
        phi = start[0] / (k[K_GX] * k[K_R])
        state = np.array([theta, theta, phi, phi, 0.0, 0.0, 0.0, 0.0])  # hanging, at rest
    return traj, state, path_params, custom


def vector_reset_arguments(num_envs: int, seed, options) -> tuple[list, np.ndarray, Any, dict]:
    """Check a vector env's ``reset(seed, options)``: per-sub-env seeds, the reset mask, the
    initial states (``(num_envs, 8)`` or None) and the options, as the vector envs read them.
    """
    n = num_envs
    if seed is None:
        seeds = [None] * n
    elif checks.is_integer(seed):
        seeds = [int(seed) + i for i in range(n)]
    else:
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed must be an int, None or a list of {n} seeds, got {seed!r}")
    options = check_reset_options(options, ("trajectory", "initial_state", "reset_mask"))
    mask = options.get("reset_mask")
    if mask is None:
        mask = np.ones(n, dtype=np.bool_)
    else:
        mask = np.asarray(mask)
        if mask.shape != (n,) or mask.dtype != np.bool_:
            raise ValueError(f"reset_mask must be a boolean array of shape ({n},)")
    initial = options.get("initial_state")
    if initial is not None:
        initial = np.asarray(initial, dtype=np.float64)
        if initial.shape == (8,):
            initial = np.broadcast_to(initial, (n, 8))
        if initial.shape != (n, 8) or not np.all(np.isfinite(initial)):
            raise ValueError(
                f"initial_state must be 8 finite numbers or an array ({n}, 8), "
                f"got shape {initial.shape}"
            )
    return seeds, mask, initial, options


def check_action(action, reset_done: bool) -> np.ndarray:
    """``action`` as a float64 array of shape (2,); ``ResetNeeded`` before the first reset."""
    if not reset_done:
        raise gym.error.ResetNeeded("Call reset before step.")
    act = np.asarray(action, dtype=np.float64)
    if act.shape != (2,):
        raise ValueError(f"action must have shape (2,), got {act.shape}")
    return act


def noisy_observation(obs: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    """``obs`` as float32, with Gaussian noise of ``std`` added and clipped to the bounds."""
    if std > 0.0:
        obs = np.clip(obs + std * rng.standard_normal(obs.shape), -OBS_HIGH, OBS_HIGH)
    return obs.astype(np.float32)


def randomized_plant(config, model: str, rng: np.random.Generator):
    """``(kernel constants, drawn values)`` of one episode's plant under ``config.randomize``:
    each field scaled by ``U(1 - r, 1 + r)``, drawn in the order of ``config.randomize``."""
    from ._kernels import kernel_constants

    values = {
        name: float(getattr(config.params, name) * rng.uniform(1.0 - r, 1.0 + r))
        for name, r in config.randomize.items()
    }
    params = config.params.replace(**values)
    return kernel_constants(model_constants(params, model), config), values
