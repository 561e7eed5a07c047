"""The search spaces of ``agents.tune``: what a trial samples, as ``agents.train`` overrides,
and the inverse, the search-space parameters of a YAML entry."""

from __future__ import annotations

import json
from typing import Any

from sphere_env.checks import choice

from .algos import base_algo
from .hyperparameters import ACTION_CURVES, action_curve

__all__ = [
    "RANDOMIZE_RANGES",
    "SEARCH_SPACES",
    "SQUARED_ERROR_WEIGHTS",
    "OFFERED_LATER",
    "entry_params",
    "overrides_of",
    "sampled_overrides",
]


#: Squared-error reward weights searched (1/m): agents.train's ``squared_error_weight``.
SQUARED_ERROR_WEIGHTS = [0.0, 1.0, 3.0, 10.0, 30.0]
#: Domain-randomization ranges searched: ``r`` of the env's ``randomize`` on both masses.
RANDOMIZE_RANGES = [0.0, 0.1, 0.2, 0.3]


def _training_choices(trial) -> dict[str, Any]:
    """The training reward and plant distribution, searched for every algorithm: the weight
    of the squared-error penalty and the range of the sphere and pendulum mass randomization
    (``randomize_range`` 0: factor 1, the nominal plant)."""
    r = trial.suggest_categorical("randomize_range", RANDOMIZE_RANGES)
    return {
        "squared_error_weight": trial.suggest_categorical(
            "squared_error_weight", SQUARED_ERROR_WEIGHTS
        ),
        "randomize.sphere_mass": r,
        "randomize.pendulum_mass": r,
    }


def _ppo_space(trial) -> dict[str, Any]:
    lr = trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True)
    return {
        "learning_rate": f"lin_{lr:.3g}",
        "n_steps": trial.suggest_categorical("n_steps", [64, 128, 256]),
        "batch_size": trial.suggest_categorical("batch_size", [512, 1024, 2048, 4096]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "gamma_horizon": trial.suggest_categorical("gamma_horizon", [2.0, 4.0, 8.0]),
        "policy_kwargs.log_std_init": trial.suggest_float("log_std_init", -2.5, -0.5),
        **_training_choices(trial),
    }


def _sac_space(trial) -> dict[str, Any]:
    width = trial.suggest_categorical("net_width", [64, 128, 256])
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "n_steps": trial.suggest_categorical("n_steps", [1, 3, 5, 8]),
        "target_entropy": trial.suggest_float("target_entropy", -8.0, -1.0),
        "action_scale": trial.suggest_categorical("action_scale", [0.2, 0.4, 0.6, 1.0]),
        "reward_scale": trial.suggest_categorical("reward_scale", [1.0, 10.0, 30.0]),
        "gamma_horizon": trial.suggest_categorical("gamma_horizon", [2.0, 4.0, 8.0]),
        "policy_kwargs.net_arch": [width, width],
        **_training_choices(trial),
        # offered after the first studies had run: their trials map linearly (OFFERED_LATER)
        "action_curve": trial.suggest_categorical("action_curve", list(ACTION_CURVES)),
    }


def _tqc_space(trial) -> dict[str, Any]:
    # SAC's space, and how many of each critic's 25 quantiles the target drops (its overestimation
    # control; sb3-contrib's default is 2).
    return {
        **_sac_space(trial),
        "top_quantiles_to_drop_per_net": trial.suggest_categorical(
            "top_quantiles_to_drop_per_net", [0, 2, 5]
        ),
    }


#: The sampled hyperparameters of each algorithm, as ``agents.train`` override keys; SBX's SAC
#: and TQC search the spaces of the algorithms they reimplement.
SEARCH_SPACES = {
    "ppo": _ppo_space,
    "sac": _sac_space,
    "tqc": _tqc_space,
    "sbx_sac": _sac_space,
    "sbx_tqc": _tqc_space,
}


class _SpaceCheck:
    """A stand-in for an Optuna trial that returns given values and notes those the search
    space does not offer."""

    def __init__(self, params: dict[str, Any]):
        self.params, self.problems = params, []

    def suggest_categorical(self, name, choices):
        if self.params[name] not in choices:
            self.problems.append(
                f"{name} must be one of {tuple(choices)}, got {self.params[name]!r}"
            )
        return self.params[name]

    def suggest_float(self, name, low, high, log=False):
        if not low <= self.params[name] <= high:
            self.problems.append(f"{name} must be in [{low}, {high}], got {self.params[name]!r}")
        return self.params[name]


def _learning_rate(value) -> float:
    """A YAML learning rate as the search space samples it: ``lin_<x>`` is ``x``."""
    if isinstance(value, str) and value.startswith("lin_"):
        return float(value[4:])
    return float(value)


def entry_params(algo: str, entry: dict[str, Any]) -> dict[str, Any]:
    """The search-space parameters of a YAML entry (the inverse of :data:`SEARCH_SPACES`), so
    that a study can start from the entry's own values (``--enqueue-defaults``).

    Raises ``ValueError`` if the entry lies outside the search space: a value the space does
    not offer, or a randomization other than both masses by the same range.
    """
    choice(algo, "algo", tuple(SEARCH_SPACES))
    policy_kwargs = entry.get("policy_kwargs") or {}
    randomize = dict(entry.get("randomize") or {})
    r = randomize.get("sphere_mass", 0.0)
    if randomize and randomize != {"sphere_mass": r, "pendulum_mass": r}:
        raise ValueError(f"randomize must be both masses by one range, got {randomize!r}")
    params: dict[str, Any] = {
        "learning_rate": _learning_rate(entry["learning_rate"]),
        "gamma_horizon": entry["gamma_horizon"],
        "randomize_range": r,
        "squared_error_weight": entry.get("squared_error_weight", 0.0),
    }
    if algo == "ppo":
        for key in ("n_steps", "batch_size", "n_epochs", "gae_lambda", "clip_range"):
            params[key] = entry[key]
        params["log_std_init"] = policy_kwargs["log_std_init"]
    else:
        width, *rest = policy_kwargs["net_arch"]
        if rest != [width]:
            raise ValueError(f"net_arch must be two equal layers, got {policy_kwargs['net_arch']}")
        params["net_width"] = width
        for key in ("batch_size", "tau", "n_steps", "target_entropy", "action_scale"):
            params[key] = entry[key]
        params["reward_scale"] = entry.get("reward_scale", 1.0)
        params["action_curve"] = action_curve(entry)
    if base_algo(algo) == "tqc":  # sb3-contrib's (and SBX's) default where the entry does not say
        params["top_quantiles_to_drop_per_net"] = entry.get("top_quantiles_to_drop_per_net", 2)
    check = _SpaceCheck(params)
    SEARCH_SPACES[algo](check)
    if check.problems:
        raise ValueError(check.problems[0])
    return params


def _to_yaml_value(value: Any) -> str:
    return json.dumps(value) if isinstance(value, list) else str(value)


def sampled_overrides(algo: str, trial) -> list[str]:
    """The ``key=value`` overrides of the values ``trial`` samples from the search space."""
    return [f"{k}={_to_yaml_value(v)}" for k, v in SEARCH_SPACES[algo](trial).items()]


#: Choices the search spaces gained after some studies had run, and the value that those
#: studies' trials used without sampling it.
OFFERED_LATER = {"action_curve": "linear"}


def overrides_of(params: dict[str, Any], algo: str) -> list[str]:
    """The ``key=value`` overrides of a trial's parameters (replays its search space); a
    choice offered after the trial ran takes its value of :data:`OFFERED_LATER`."""
    import optuna

    return sampled_overrides(algo, optuna.trial.FixedTrial({**OFFERED_LATER, **params}))
