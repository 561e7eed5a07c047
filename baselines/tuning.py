"""The tuning objective every controller family shares: tracking error on training tasks only.

A policy is scored (:func:`training_score`) by the mean over the training episodes of the
penalized RMS tracking error (:func:`penalized_rms`): random ``step``, ``line`` and ``circle``
tasks at the env reset seeds :data:`TRAIN_SEEDS`, each on the nominal plant and on plants drawn
by the env's ``randomize`` option (:data:`PLANTS`). The seeds are disjoint from the benchmark's
evaluation seeds (0-9), from ``agents.train``'s evaluation seeds (``10_000 + seed``) and from
its training tasks (``1_000_000 + seed + i``); no test task (the benchmark's evaluation seeds,
the paper circle, the robustness conditions) is run here. ``studies.tuning`` tunes the classical
controllers and ``agents.tune`` the learners' hyperparameters with it (``docs/protocol.md``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401  (registers the env ids)

__all__ = [
    "FAIL_ERROR",
    "FAIL_PENALTY",
    "PLANTS",
    "RANDOMIZE",
    "TASKS",
    "TRAIN_SEEDS",
    "episode_scores",
    "penalized_rms",
    "training_episodes",
    "training_score",
]

#: Env reset seeds of the training tasks: disjoint from the benchmark's evaluation seeds (0-9).
TRAIN_SEEDS = tuple(range(100, 110))
#: The randomized task kinds of the training distribution.
TASKS = ("step", "line", "circle")
#: Domain randomization of the randomized training plants (the env's ``randomize`` option).
RANDOMIZE = {"sphere_mass": 0.2, "pendulum_mass": 0.2}
#: The plants every training task runs on: the env's ``randomize`` argument per plant name.
PLANTS = {"nominal": None, "randomized": RANDOMIZE}
#: An episode fails when its tracking error ever reaches this (m) or goes non-finite.
FAIL_ERROR = 1.0
#: The score (m) of a failed episode, above the RMS error of any episode that does not fail.
FAIL_PENALTY = 2.0


def penalized_rms(errors, valid, failed) -> np.ndarray:
    """Per-episode RMS tracking error, :data:`FAIL_PENALTY` for failed episodes.

    Parameters
    ----------
    errors : array_like, shape (T, N)
        Tracking errors (m) of ``N`` episodes at the control instants, ``t = 0`` included.
    valid : array_like of bool, shape (T, N)
        Which entries belong to the episode (an episode may end before ``T``).
    failed : array_like of bool, shape (N,)
        Episodes known to have failed (non-finite state or action).

    Returns
    -------
    ndarray, shape (N,)
        ``sqrt(mean(e^2))`` over each episode's entries, or :data:`FAIL_PENALTY` where the
        episode failed, its error is not finite or it ever reached :data:`FAIL_ERROR`.
    """
    errors = np.asarray(errors, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    failed = np.asarray(failed, dtype=bool)
    if errors.ndim != 2 or valid.shape != errors.shape or failed.shape != errors.shape[1:]:
        raise ValueError(
            f"errors and valid must have shape (T, N) and failed (N,), got {errors.shape}, "
            f"{valid.shape} and {failed.shape}"
        )
    if not valid.any(axis=0).all():
        raise ValueError("valid must hold at least one entry per episode")
    sq = np.where(valid, errors, 0.0) ** 2
    rms = np.sqrt(sq.sum(axis=0) / valid.sum(axis=0))
    peak = np.where(valid, errors, -np.inf).max(axis=0)
    bad = failed | ~np.isfinite(rms) | ~(peak < FAIL_ERROR)
    return np.where(bad, FAIL_PENALTY, rms)


def episode_scores(
    policy, env_id: str, control_dt: float, task: str, seeds: Sequence[int], randomize=None
) -> tuple[np.ndarray, int]:
    """``(penalized RMS error per seed, control steps run)``: one episode per env reset seed,
    all at once in the native vector env, with the policy's deterministic batched actions.

    An action that is not finite fails its episode (the env then gets a zero action).
    """
    if len(seeds) == 0:
        raise ValueError("seeds must hold at least one env reset seed")
    venv = gym.make_vec(
        env_id, num_envs=len(seeds), task=task, control_dt=control_dt, randomize=randomize
    )
    try:
        obs, info = venv.reset(seed=[int(s) for s in seeds])
        n = len(seeds)
        errors = [np.asarray(info["tracking_error"], dtype=np.float64)]
        valid = [np.ones(n, dtype=bool)]
        live = np.ones(n, dtype=bool)
        failed = np.asarray(info["nonfinite"], dtype=bool).copy()
        steps = 0
        while live.any():
            action, _ = policy.predict(obs, deterministic=True)
            action = np.asarray(action, dtype=np.float64).reshape(n, -1)
            finite = np.isfinite(action).all(axis=1)
            failed |= live & ~finite
            obs, _, terminated, truncated, info = venv.step(np.where(finite[:, None], action, 0.0))
            errors.append(np.asarray(info["tracking_error"], dtype=np.float64))
            valid.append(live.copy())
            failed |= live & np.asarray(info["nonfinite"], dtype=bool)
            steps += int(live.sum())
            live &= ~np.asarray(terminated | truncated, dtype=bool)
    finally:
        venv.close()
    return penalized_rms(np.array(errors), np.array(valid), failed), steps


def training_episodes(
    policy,
    env_id: str,
    control_dt: float,
    seeds: Sequence[int] = TRAIN_SEEDS,
    tasks: Sequence[str] = TASKS,
    plants: Mapping[str, dict | None] = PLANTS,
) -> dict[str, Any]:
    """Penalized RMS errors of ``policy`` on the training tasks.

    Returns
    -------
    dict
        ``"scores"``: ndarray of shape ``(len(plants), len(tasks), len(seeds))`` (m);
        ``"env_steps"``: control steps run; ``"plants"``, ``"tasks"``, ``"seeds"``: the axes.
    """
    scores, steps = [], 0
    for randomize in plants.values():
        row = []
        for task in tasks:
            s, k = episode_scores(policy, env_id, control_dt, task, seeds, randomize)
            row.append(s)
            steps += k
        scores.append(row)
    return {
        "scores": np.array(scores),
        "env_steps": steps,
        "plants": list(plants),
        "tasks": list(tasks),
        "seeds": [int(s) for s in seeds],
    }


def training_score(policy, env_id: str, control_dt: float, **kwargs) -> tuple[float, dict]:
    """``(mean penalized RMS error (m), training_episodes record)`` of ``policy``; ``kwargs``
    go to :func:`training_episodes`."""
    record = training_episodes(policy, env_id, control_dt, **kwargs)
    return float(np.mean(record["scores"])), record
