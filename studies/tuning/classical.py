"""Optuna studies of the classical controllers' parameters on the training distribution."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from baselines import LQR, MPC, ComputedTorquePD
from sphere_env.protocol import (
    FAIL_ERROR,
    FAIL_PENALTY,
    PLANTS,
    RANDOMIZE,
    TASKS,
    TRAIN_SEEDS,
    penalized_rms,
    training_episodes,
)
from sphere_env.registration import MODEL_OF_ID

__all__ = [
    "CONTROLLER_MODEL",
    "FAIL_ERROR",
    "FAIL_PENALTY",
    "FAMILIES",
    "PLANTS",
    "RANDOMIZE",
    "TASKS",
    "TRAIN_SEEDS",
    "make_controller",
    "penalized_rms",
    "training_episodes",
    "training_score",
    "tune_family",
]

#: The decoupled model a model-based controller uses on each tuned env (the ids' own models).
CONTROLLER_MODEL = MODEL_OF_ID
#: Controller families: ``ct`` (ComputedTorquePD), ``lqr`` (LQR), ``mpc`` (MPC).
FAMILIES = ("ct", "lqr", "mpc")

# Log-uniform ranges of the four diagonal state weights on (q1, q2, dq1, dq2) deviations.
# The torque weight stays 1: scaling Q and R together gives the same controller.
WEIGHT_RANGES = ((1.0, 1e4), (1e-4, 1e2), (1e-2, 1e3), (1e-4, 1e2))
CT_RANGES = {"kp": (0.1, 100.0), "kv": (0.1, 50.0)}
MPC_HORIZONS = (3, 30)  # control steps


def make_controller(family: str, env_id: str, control_dt: float, params: Mapping[str, Any]):
    """The controller of ``family`` for ``env_id`` with ``params`` (constructor arguments)."""
    if env_id not in CONTROLLER_MODEL:
        raise ValueError(f"env_id must be one of {sorted(CONTROLLER_MODEL)}, got {env_id!r}")
    model = CONTROLLER_MODEL[env_id]
    params = {k: v for k, v in params.items() if k != "model"}
    if family == "ct":
        return ComputedTorquePD(model=model, **params)
    if family == "lqr":
        return LQR(control_dt, model=model, **params)
    if family == "mpc":
        return MPC(control_dt, model=model, **params)
    raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")


def training_score(family, env_id, control_dt, params, **kwargs) -> tuple[float, dict]:
    """``(mean penalized RMS error (m), record)`` of ``family`` with ``params`` on the training
    tasks (:func:`sphere_env.protocol.training_score`); a controller that cannot be built (e.g. LQR
    weights with no stabilizing solution) scores :data:`FAIL_PENALTY`."""
    try:
        policy = make_controller(family, env_id, control_dt, params)
    except ValueError:
        return FAIL_PENALTY, {"scores": None, "env_steps": 0}
    record = training_episodes(policy, env_id, control_dt, **kwargs)
    return float(np.mean(record["scores"])), record


def _weights_space(trial) -> list[float]:
    return [
        trial.suggest_float(f"w{i}", lo, hi, log=True) for i, (lo, hi) in enumerate(WEIGHT_RANGES)
    ]


def suggest_params(family: str, trial) -> dict[str, Any]:
    """Constructor arguments of ``family`` sampled by an Optuna ``trial``."""
    if family == "ct":
        return {k: trial.suggest_float(k, lo, hi, log=True) for k, (lo, hi) in CT_RANGES.items()}
    if family == "lqr":
        return {"state_weights": _weights_space(trial), "torque_weight": 1.0}
    if family == "mpc":
        weights = _weights_space(trial)
        horizon = trial.suggest_int("horizon", *MPC_HORIZONS)
        return {"state_weights": weights, "torque_weight": 1.0, "horizon": horizon}
    raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")


def default_trial(family: str, control_dt: float) -> dict[str, float]:
    """The library's default parameters as trial values (enqueued first): the paper's CT gains
    ``kp = kv = 1``; the LQR's default weights ``(10, 0, 1, 0.1)`` (the pendulum weight at the
    range's lower bound); for the MPC the same weights and its default 1.5 s horizon."""
    if family == "ct":
        return {"kp": 1.0, "kv": 1.0}
    weights = {"w0": 10.0, "w1": WEIGHT_RANGES[1][0], "w2": 1.0, "w3": 0.1}
    if family == "lqr":
        return weights
    horizon = min(MPC_HORIZONS[1], max(MPC_HORIZONS[0], math.ceil(1.5 / control_dt)))
    return {**weights, "horizon": horizon}


def _rounded(value):
    if isinstance(value, float):
        return float(f"{value:.4g}")
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def tune_family(
    family: str,
    env_id: str,
    control_dt: float,
    trials: int,
    sampler_seed: int = 0,
    progress: Callable[[str], None] | None = None,
    **episode_kwargs,
) -> dict[str, Any]:
    """Run one TPE study (``trials`` trials, the library default enqueued first); its result.

    Returns
    -------
    dict
        ``params`` (the best constructor arguments, rounded to 4 significant digits, with the
        controller ``model``), ``score_m`` (their mean penalized RMS error on the training
        tasks, re-run after rounding), ``per_plant_task_m``, ``failed_episodes``,
        ``default_score_m`` (the library default's score), ``budget`` (trials, env steps, CPU
        and wall seconds) and the study's settings.
    """
    import optuna

    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be an integer >= 1, got {trials!r}")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    cpu0, wall0 = time.process_time(), time.time()
    steps = 0
    sampler = optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=min(10, trials))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    study.enqueue_trial(default_trial(family, control_dt))

    def objective(trial) -> float:
        nonlocal steps
        value, record = training_score(
            family, env_id, control_dt, suggest_params(family, trial), **episode_kwargs
        )
        steps += record["env_steps"]
        if progress is not None:
            progress(f"{family} {env_id} {control_dt:g} s trial {trial.number}: {value:.5f} m")
        return value

    study.optimize(objective, n_trials=trials)
    best = study.best_trial
    params = _rounded(suggest_params(family, optuna.trial.FixedTrial(best.params)))
    score, record = training_score(family, env_id, control_dt, params, **episode_kwargs)
    steps += record["env_steps"]
    scores = record["scores"]
    per = {}
    if scores is not None:
        for p, plant in enumerate(record["plants"]):
            per[plant] = {t: float(scores[p, k].mean()) for k, t in enumerate(record["tasks"])}
    return {
        "params": {"model": CONTROLLER_MODEL[env_id], **params},
        "score_m": score,
        "per_plant_task_m": per,
        "failed_episodes": int((scores > FAIL_ERROR).sum()) if scores is not None else None,
        "default_score_m": float(study.trials[0].value),
        "best_trial": best.number,
        "budget": {
            "trials": len(study.trials),
            "env_steps": steps,
            "cpu_s": round(time.process_time() - cpu0, 1),
            "wall_s": round(time.time() - wall0, 1),
        },
        "sampler": f"TPESampler(seed={sampler_seed}, n_startup_trials={min(10, trials)})",
    }
