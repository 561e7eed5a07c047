"""Tuned parameters of the classical controllers, as shipped JSON data files.

``ct.json`` (:class:`~baselines.ComputedTorquePD`), ``lqr.json`` (:class:`~baselines.LQR`) and
``mpc.json`` (:class:`~baselines.MPC`) hold one entry per env id and control period, written by
``python -m studies.tuning --out baselines/tuned``: the best parameters of an Optuna study on
training tasks only (env reset seeds disjoint from the benchmark's evaluation seeds), its score,
budget and command. ``docs/background/protocol.md`` describes the protocol.

Example
-------
>>> from baselines import LQR
>>> from baselines.tuned import tuned_params
>>> policy = LQR(0.1, **tuned_params("lqr", "SphereRoll-v1", 0.1))  # doctest: +SKIP
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

__all__ = ["CONTROLLERS", "TUNED_DIR", "tuned_entry", "tuned_params", "tuned_tables"]

TUNED_DIR = Path(__file__).resolve().parent
#: Controller names accepted by :func:`tuned_params` (and their data files).
CONTROLLERS = ("ct", "lqr", "mpc")


@cache
def _table(controller: str) -> dict[str, Any]:
    return json.loads((TUNED_DIR / f"{controller}.json").read_text())


def _key(control_dt) -> str:
    if isinstance(control_dt, bool) or not isinstance(control_dt, (int, float)):
        raise ValueError(f"control_dt must be a period in (0, inf) s, got {control_dt!r}")
    if not control_dt > 0:
        raise ValueError(f"control_dt must be a period in (0, inf) s, got {control_dt!r}")
    return f"{float(control_dt):g}"


def tuned_entry(controller: str, env_id: str, control_dt: float) -> dict[str, Any]:
    """The whole record of one tuned entry: ``params``, ``score_m``, ``budget``, ``command``...

    Raises
    ------
    ValueError
        For an unknown controller, or an env id or control period that was not tuned.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    key = _key(control_dt)
    entries = _table(controller)["entries"]
    if env_id not in entries:
        raise ValueError(
            f"env_id must be one of {sorted(entries)} (tuned for {controller}), got {env_id!r}"
        )
    if key not in entries[env_id]:
        raise ValueError(
            f"control_dt must be one of {sorted(entries[env_id], key=float)} s (tuned for "
            f"{controller} on {env_id}), got {control_dt!r}"
        )
    return json.loads(json.dumps(entries[env_id][key]))  # a copy


def tuned_params(controller: str, env_id: str, control_dt: float) -> dict[str, Any]:
    """Constructor keyword arguments of the tuned ``controller`` for ``env_id`` at ``control_dt``.

    Parameters
    ----------
    controller : {"ct", "lqr", "mpc"}
    env_id : str
        ``"SphereRoll-v0"`` or ``"SphereRoll-v1"``.
    control_dt : float
        Control period (s) the parameters were tuned at.

    Returns
    -------
    dict
        E.g. ``{"model": "rolling", "state_weights": [...], "torque_weight": 1.0}`` for the
        LQR: pass as ``LQR(control_dt, **params)``; ``ComputedTorquePD(**params)`` for
        ``"ct"``.
    """
    return tuned_entry(controller, env_id, control_dt)["params"]


def tuned_tables() -> dict[str, dict[str, Any]]:
    """Every controller's tuned entries (parameters, score, budget, command), as shipped."""
    return {c: json.loads(json.dumps(_table(c)["entries"])) for c in CONTROLLERS}
