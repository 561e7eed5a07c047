"""Every policy the studies compare, by name: classical controllers and shipped agents.

- ``CT-paper``: the paper's computed-torque PD, Kp = Kv = 1;
- ``CT-tuned``: computed-torque PD with :data:`CT_TUNED` gains (critically damped at 3 rad/s),
  picked from a small grid on SphereRoll-v0's circle and step;
- ``FuzzyPD``: the paper's PD-type fuzzy controller;
- ``LQR``: the discrete LQR with the baselines' default weights;
- ``LQR-tuned``: the LQR with :data:`LQR_TUNED` weights, picked from a grid on the paper circle
  at 0.1 and 0.15 s;
- ``MPC``: linear MPC with the torque bound as a constraint (its default weights: those of
  ``LQR-tuned`` on the rolling model, of ``LQR`` on the printed one, torque weight 1), at
  control periods of at least :data:`MPC_MIN_DT` (at 1 ms its 60-step horizon costs about
  0.5 ms per step and covers only 60 ms);
- ``PPO``, ``SAC``: the shipped agents (``agents.load_pretrained``); those of SphereRoll-v1
  drive the 3D robot too (the sim-to-sim gap), on SphereRoll3D-v0 and -v1;
- ``Follower3D``: :class:`baselines.PathFollower3D`, on SphereRoll3D-v1 only;
- ``PPO-3D``: the PPO agent fine-tuned on SphereRoll3D-v1 (at 0.1 s), on that env only.

Model-based controllers use the model of the env they run on (:func:`controller_model`) with
the nominal parameters.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from agents.pretrained import find_pretrained
from baselines import LQR, MPC, ComputedTorquePD, FuzzyPD, PathFollower3D
from baselines.lqr import TUNED_WEIGHTS

__all__ = [
    "CLASSICAL",
    "LEARNED",
    "POLICIES",
    "CT_TUNED",
    "LQR_TUNED",
    "MPC_MIN_DT",
    "controller_model",
    "load_factory",
    "make_policy",
]

CLASSICAL = ("CT-paper", "CT-tuned", "FuzzyPD", "LQR", "LQR-tuned", "MPC", "Follower3D")
LEARNED = ("PPO", "SAC", "PPO-3D")
POLICIES = CLASSICAL + LEARNED
#: Tuned computed-torque gains.
CT_TUNED = {"kp": 9.0, "kv": 6.0}
#: Tuned LQR weights per controller model (``baselines.lqr.TUNED_WEIGHTS``).
LQR_TUNED = TUNED_WEIGHTS
#: Shortest control period (s) the benchmark runs MPC at.
MPC_MIN_DT = 0.01


def controller_model(env_id: str) -> str:
    """The decoupled model a model-based controller uses on ``env_id``."""
    return "paper" if env_id == "SphereRoll-v0" else "rolling"


def load_factory(spec: str) -> Callable:
    """The callable ``module:name`` (e.g. ``my_controllers:make``), importable from the current
    folder or the Python path; it is called as ``factory(env_id, control_dt)`` and returns a
    policy with ``predict`` (or None where it has none)."""
    module_name, sep, attr = str(spec).partition(":")
    if not (sep and module_name and attr):
        raise ValueError(f"policy factory must be 'module:function', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(
            f"policy factory module {module_name!r} cannot be imported: {exc}"
        ) from exc
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ValueError(f"policy factory {spec!r}: {module_name} has no callable {attr!r}")
    return factory


def make_policy(name: str, env_id: str, control_dt: float, pretrained_dir=None, custom=None):
    """The policy ``name`` for ``env_id`` at ``control_dt``, or None where it does not exist.

    ``custom`` maps further names to ``module:function`` factories (:func:`load_factory`).
    """
    if custom and name in dict(custom):
        return load_factory(dict(custom)[name])(env_id, control_dt)
    model = controller_model(env_id)
    if name == "CT-paper":
        return ComputedTorquePD(1.0, 1.0, model=model)
    if name == "CT-tuned":
        return ComputedTorquePD(model=model, **CT_TUNED)
    if name == "FuzzyPD":
        return FuzzyPD(model=model)
    if name == "LQR":
        return LQR(control_dt, model=model)
    if name == "LQR-tuned":
        return LQR(control_dt, model=model, **LQR_TUNED[model])
    if name == "MPC":
        return MPC(control_dt, model=model) if control_dt >= MPC_MIN_DT else None
    if name == "Follower3D":
        return PathFollower3D(control_dt) if env_id == "SphereRoll3D-v1" else None
    if name == "PPO-3D":  # trained on the 3D robot: only there
        if env_id != "SphereRoll3D-v1":
            return None
        return find_pretrained("ppo", env_id, control_dt, pretrained_dir)
    if name in LEARNED:
        agent_env = "SphereRoll-v1" if env_id.startswith("SphereRoll3D") else env_id
        return find_pretrained(name.lower(), agent_env, control_dt, pretrained_dir)
    raise ValueError(f"policy must be one of {POLICIES}, got {name!r}")
