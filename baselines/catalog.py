"""Every classical controller by name, made for an env id and a control period.

The names are the benchmark's rows: ``CT-paper`` (the paper's computed-torque PD,
Kp = Kv = 1), ``CT-tuned``, ``FuzzyPD``, ``LQR`` (default weights), ``LQR-tuned``, ``MPC``,
``Follower3D`` (:class:`baselines.PathFollower3D`, for SphereRoll3D-v1's heading-frame
observation only) and ``LQR-circle``.

``CT-tuned``, ``LQR-tuned`` and ``MPC`` take the values an Optuna study picked on training
tasks only (:mod:`baselines.tuned`), for the env and control period they drive (the 3D robot:
SphereRoll-v1's); ``CT-tuned`` and ``LQR-tuned`` exist only at the tuned periods, ``MPC`` keeps
its own defaults elsewhere. ``LQR-circle`` is the LQR whose weights were picked on the paper
circle (:data:`baselines.lqr.TUNED_WEIGHTS`): tuned on a test task, kept to show what that is
worth, never the classical reference. A model-based controller uses the decoupled model of the
env it runs on (:func:`sphere_env.registration.decoupled_model`).
"""

from __future__ import annotations

from sphere_env.registration import decoupled_model

from .computed_torque import ComputedTorquePD
from .follower3d import PathFollower3D
from .fuzzy import FuzzyPD
from .lqr import LQR, TUNED_WEIGHTS
from .mpc import MPC
from .tuned import tuned_params

__all__ = ["CONTROLLERS", "make_controller"]

CONTROLLERS = (
    "CT-paper",
    "CT-tuned",
    "FuzzyPD",
    "LQR",
    "LQR-tuned",
    "MPC",
    "Follower3D",
    "LQR-circle",
)


def _tuned(controller: str, env_id: str, control_dt: float) -> dict | None:
    """The training-tuned keyword arguments (the model left out), or None where not tuned."""
    tuned_env = "SphereRoll-v0" if decoupled_model(env_id) == "paper" else "SphereRoll-v1"
    try:
        params = tuned_params(controller, tuned_env, control_dt)
    except ValueError:
        return None
    params.pop("model", None)
    return params


def make_controller(name: str, env_id: str, control_dt: float, params=None):
    """The controller ``name`` for ``env_id`` at ``control_dt``, or None where it has none.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    env_id : str
        The env it will drive: it fixes the controller's model (``Follower3D`` exists for
        ``SphereRoll3D-v1`` only).
    control_dt : float
        The env's control period (s).
    params : SphereParams or dict or None
        The controller's own robot (default: the paper's).
    """
    model = decoupled_model(env_id)
    if name == "CT-paper":
        return ComputedTorquePD(1.0, 1.0, params=params, model=model)
    if name == "CT-tuned":
        tuned = _tuned("ct", env_id, control_dt)
        return None if tuned is None else ComputedTorquePD(params=params, model=model, **tuned)
    if name == "FuzzyPD":
        return FuzzyPD(params=params, model=model)
    if name == "LQR":
        return LQR(control_dt, params=params, model=model)
    if name == "LQR-tuned":
        tuned = _tuned("lqr", env_id, control_dt)
        return None if tuned is None else LQR(control_dt, params=params, model=model, **tuned)
    if name == "LQR-circle":
        return LQR(control_dt, params=params, model=model, **TUNED_WEIGHTS[model])
    if name == "MPC":
        tuned = _tuned("mpc", env_id, control_dt) or {}
        return MPC(control_dt, params=params, model=model, **tuned)
    if name == "Follower3D":
        return PathFollower3D(control_dt, params=params) if env_id == "SphereRoll3D-v1" else None
    raise ValueError(f"name must be one of {CONTROLLERS}, got {name!r}")
