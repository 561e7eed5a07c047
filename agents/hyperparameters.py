"""Hyperparameters of ``agents.train``: rl-zoo-style YAML files, ``key=value`` overrides, and
their split into the training script's own settings and the algorithm's keyword arguments."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .algos import activation, base_algo, jax_activation

__all__ = [
    "HYPERPARAMS_DIR",
    "OWN_KEYS",
    "ACTION_CURVES",
    "action_curve",
    "action_metadata",
    "action_scale",
    "mapped_action",
    "load_hyperparams",
    "apply_overrides",
    "linear_schedule",
    "resolve_hyperparams",
]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
# Keys of the YAML files that agents.train uses itself rather than passing to the algorithm.
OWN_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "gamma_horizon",
    "reward_scale",
    "squared_error_weight",
    "tilt_weight",
    "action_scale",
    "action_curve",
    "randomize",
)
#: How ``action_scale`` maps the agent's action ``u`` in [-1, 1] onto the torque range:
#: ``"linear"`` ``scale * u``; ``"cubic"`` ``scale * u + (1 - scale) * u**3``, as fine as the
#: linear map near zero (slope ``scale``) yet reaching the full torque at ``|u| = 1``.
ACTION_CURVES = ("linear", "cubic")


# -- hyperparameters ------------------------------------------------------------------------
def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The YAML entry of ``env_id`` in ``path`` (default ``agents/hyperparams/<algo>.yml``; an
    SBX algorithm reads the file of the algorithm it reimplements, ``sbx_tqc`` ``tqc.yml``)."""
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{base_algo(algo)}.yml"
    with open(path) as fh:
        table = yaml.safe_load(fh)
    if env_id not in table:
        raise ValueError(
            f"env must be one of {sorted(table)} (the entries of {path}), got {env_id!r}"
        )
    return dict(table[env_id])


def apply_overrides(hp: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """``key=value`` overrides (YAML values, dotted keys into nested dicts) applied to a copy."""
    hp = json.loads(json.dumps(hp))
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"hyperparams must be key=value items, got {item!r}")
        key, value = item.split("=", 1)
        target = hp
        *parents, last = key.split(".")
        for part in parents:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise ValueError(f"hyperparams key {key!r}: {part!r} is not a dict")
        target[last] = yaml.safe_load(value)
    return hp


def linear_schedule(initial: float):
    """Linear decay from ``initial`` to 0 over training (SB3 passes progress 1 -> 0)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def action_scale(hp: dict[str, Any]) -> float:
    """The ``action_scale`` of a YAML entry, in (0, 1] (default 1): the agent's actions in
    [-1, 1] are multiplied by it, so it acts in ``action_scale * max_torque``."""
    scale = hp.get("action_scale", 1.0)
    if isinstance(scale, bool) or not (isinstance(scale, (int, float)) and 0.0 < scale <= 1.0):
        raise ValueError(f"action_scale must be in (0, 1], got {scale!r}")
    return float(scale)


def action_curve(hp: dict[str, Any]) -> str:
    """The ``action_curve`` of a YAML entry, one of :data:`ACTION_CURVES` (default linear)."""
    curve = hp.get("action_curve", "linear")
    if curve not in ACTION_CURVES:
        raise ValueError(f"action_curve must be one of {ACTION_CURVES}, got {curve!r}")
    return curve


def action_metadata(hp: dict[str, Any]) -> dict[str, Any]:
    """The ``action_scale`` and ``action_curve`` of a YAML entry that differ from the plain
    map (scale 1, linear): what an exported agent stores to act as it was trained."""
    scale, curve = action_scale(hp), action_curve(hp)
    meta: dict[str, Any] = {"action_scale": scale} if scale != 1.0 else {}
    if curve != "linear" and scale != 1.0:  # at scale 1 both curves are the identity
        meta["action_curve"] = curve
    return meta


def mapped_action(action: np.ndarray, scale: float, curve: str = "linear") -> np.ndarray:
    """The env's action of the agent's ``action`` in [-1, 1] (see :data:`ACTION_CURVES`)."""
    if curve == "cubic":
        return scale * action + (1.0 - scale) * action**3
    return scale * action


def resolve_hyperparams(
    hp: dict[str, Any], control_dt: float, jax: bool = False
) -> tuple[dict, dict]:
    """Split the YAML entry into (agents.train settings, algorithm keyword arguments); with
    ``jax`` (SBX), the activation is a flax function rather than a torch class."""
    own = {key: hp[key] for key in OWN_KEYS if key in hp}
    action_metadata(own)  # a bad scale or curve is refused here, before anything is built
    kwargs = {key: value for key, value in hp.items() if key not in OWN_KEYS}
    if "gamma" not in kwargs and "gamma_horizon" in own:
        kwargs["gamma"] = round(math.exp(-control_dt / float(own["gamma_horizon"])), 6)
    for key in ("learning_rate", "clip_range"):
        value = kwargs.get(key)
        if isinstance(value, str):
            match = re.fullmatch(r"lin_([0-9.eE+-]+)", value)
            if not match:
                raise ValueError(f"{key} must be a number or 'lin_<number>', got {value!r}")
            kwargs[key] = linear_schedule(float(match.group(1)))
    policy_kwargs = dict(kwargs.get("policy_kwargs") or {})
    if "activation_fn" in policy_kwargs:
        name = policy_kwargs["activation_fn"]
        policy_kwargs["activation_fn"] = jax_activation(name) if jax else activation(name)
    kwargs["policy_kwargs"] = policy_kwargs
    return own, kwargs


# -- environments ---------------------------------------------------------------------------
