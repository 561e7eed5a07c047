"""Every classical controller by name, made for an env id and a control period.

The names are the benchmark's rows: ``CT-paper`` (the paper's computed-torque PD,
Kp = Kv = 1), ``CT-tuned`` (:data:`baselines.computed_torque.TUNED_GAINS`), ``FuzzyPD``,
``LQR`` (default weights), ``LQR-tuned`` (:data:`baselines.lqr.TUNED_WEIGHTS`), ``MPC`` and
``Follower3D`` (:class:`baselines.PathFollower3D`, for SphereRoll3D-v1's heading-frame
observation only). A model-based controller uses the decoupled model of the env it runs on
(:func:`sphere_env.registration.decoupled_model`).
"""

from __future__ import annotations

from sphere_env.registration import decoupled_model

from .computed_torque import TUNED_GAINS, ComputedTorquePD
from .follower3d import PathFollower3D
from .fuzzy import FuzzyPD
from .lqr import LQR, TUNED_WEIGHTS
from .mpc import MPC

__all__ = ["CONTROLLERS", "make_controller"]

CONTROLLERS = ("CT-paper", "CT-tuned", "FuzzyPD", "LQR", "LQR-tuned", "MPC", "Follower3D")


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
        return ComputedTorquePD(params=params, model=model, **TUNED_GAINS)
    if name == "FuzzyPD":
        return FuzzyPD(params=params, model=model)
    if name == "LQR":
        return LQR(control_dt, params=params, model=model)
    if name == "LQR-tuned":
        return LQR(control_dt, params=params, model=model, **TUNED_WEIGHTS[model])
    if name == "MPC":
        return MPC(control_dt, params=params, model=model)
    if name == "Follower3D":
        return PathFollower3D(control_dt, params=params) if env_id == "SphereRoll3D-v1" else None
    raise ValueError(f"name must be one of {CONTROLLERS}, got {name!r}")
