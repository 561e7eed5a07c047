"""The tuning objective every controller family shares: tracking error on training tasks only.

A policy is scored (:func:`training_score`) by the mean over the training episodes of the
penalized RMS tracking error (:func:`penalized_rms`): random ``step``, ``line`` and ``circle``
tasks at the env reset seeds :data:`TRAIN_SEEDS`, each on the nominal plant and on plants drawn
by the env's ``randomize`` option (:data:`PLANTS`). The seeds are disjoint from the benchmark's
evaluation seeds (0-9), from ``agents.train``'s evaluation seeds (``10_000 + seed``) and from
its training tasks (``1_000_000 + seed + i``); no test task (the benchmark's evaluation seeds,
the paper circle, the robustness conditions) is run here. ``studies.tuning`` tunes the classical
controllers and ``agents.tune`` the learners' hyperparameters with it
(``docs/background/protocol.md``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .rollout import rollout_vector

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
#: An episode fails when its tracking error reaches this (m) or goes non-finite.
FAIL_ERROR = 1.0
#: The score (m) of an episode that fails at its start; one that fails later scores less, but
#: always more than :data:`FAIL_ERROR`, so above any episode that does not fail.
FAIL_PENALTY = 2.0 * FAIL_ERROR


def penalized_rms(errors, valid) -> np.ndarray:
    """Per-episode RMS tracking error, a penalty for failed episodes.

    Parameters
    ----------
    errors : array_like, shape (T, N)
        Tracking errors (m) of ``N`` episodes at the control instants, ``t = 0`` included; a
        non-finite entry marks a failure (non-finite state or action) at that instant.
    valid : array_like of bool, shape (T, N)
        Which entries belong to the episode: a prefix of each column (an episode may end
        before ``T``).

    Returns
    -------
    ndarray, shape (N,)
        ``sqrt(mean(e^2))`` over each episode's ``n`` entries, or, for an episode whose error
        first reaches :data:`FAIL_ERROR` (or is not finite) at entry ``k``,
        ``FAIL_ERROR * (1 + (n - k) / n)``: in ``(FAIL_ERROR, FAIL_PENALTY]``, the more the
        earlier it fails, and above the RMS error of every episode that does not fail (which
        stays below :data:`FAIL_ERROR`).
    """
    errors = np.asarray(errors, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    if errors.ndim != 2 or valid.shape != errors.shape:
        raise ValueError(
            f"errors and valid must have the same shape (T, N), got {errors.shape} and "
            f"{valid.shape}"
        )
    n = valid.sum(axis=0)
    if not (n > 0).all() or not (valid == (np.arange(len(valid))[:, None] < n)).all():
        raise ValueError("valid must be a non-empty prefix of every column")
    bad = valid & ~(errors < FAIL_ERROR)  # NaN and inf included
    first = np.argmax(bad, axis=0)
    rms = np.sqrt((np.where(valid, errors, 0.0) ** 2).sum(axis=0) / np.maximum(n, 1))
    penalty = FAIL_ERROR * (1.0 + (n - first) / np.maximum(n, 1))
    return np.where(bad.any(axis=0), penalty, rms)


def episode_scores(
    policy, env_id: str, control_dt: float, task: str, seeds: Sequence[int], randomize=None
) -> tuple[np.ndarray, int]:
    """``(penalized RMS error per seed, control steps run)``: one episode per env reset seed,
    all at once in the native vector env, with the policy's deterministic batched actions.

    An action that is not finite fails its episode at that instant (the env then gets a zero
    action), as a non-finite state does.
    """
    if len(seeds) == 0:
        raise ValueError("seeds must hold at least one env reset seed")
    guarded = _FiniteActions(policy)
    records = rollout_vector(
        env_id,
        [int(s) for s in seeds],
        guarded,
        control_dt,
        ("tracking_error", "nonfinite"),
        task=task,
        randomize=randomize,
    )
    bad_actions = np.array(guarded.bad)  # (calls, N): call k makes entry k + 1
    length = max(len(r["tracking_error"]) for r in records)
    errors = np.full((length, len(records)), np.inf)
    valid = np.zeros((length, len(records)), dtype=bool)
    for i, rec in enumerate(records):
        k = len(rec["tracking_error"])
        bad = np.asarray(rec["nonfinite"], dtype=bool).copy()
        bad[1:] |= bad_actions[: k - 1, i]
        errors[:k, i] = np.where(bad, np.inf, rec["tracking_error"])
        valid[:k, i] = True
    return penalized_rms(errors, valid), int(valid[1:].sum())


class _FiniteActions:
    """A policy's deterministic actions, with a non-finite row replaced by zeros and noted."""

    def __init__(self, policy):
        self.policy, self.bad = policy, []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        action, state = self.policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        action = np.asarray(action, dtype=np.float64).reshape(len(obs), -1)
        finite = np.isfinite(action).all(axis=1)
        self.bad.append(~finite)
        return np.where(finite[:, None], action, 0.0), state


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
