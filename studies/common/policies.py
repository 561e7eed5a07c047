"""Every policy the studies compare, by name: the classical controllers and the shipped agents.

- the classical controllers of :mod:`baselines.catalog` (``CT-paper``, ``CT-tuned``,
  ``FuzzyPD``, ``LQR``, ``LQR-tuned``, ``MPC``, ``Follower3D``), with their tuned parameters
  next to the controllers; the studies run ``MPC`` at control periods of at least
  :data:`MPC_MIN_DT` only (at 1 ms its 60-step horizon covers only 60 ms, at a cost per step
  close to the period's);
- ``PPO``, ``SAC``, ``TQC``, ``TQC-SBX``: the shipped agents (``agents.load_pretrained``; TQC
  is sb3-contrib's, TQC-SBX is SBX's TQC with its own tuned settings, where one is shipped);
  those of SphereRoll-v1 drive the 3D robot too (the sim-to-sim gap), on SphereRoll3D-v0 and
  -v1;
- ``PPO-3D``: the PPO agent fine-tuned on SphereRoll3D-v1, on that env only;
- ``PPO-3D-tilt``: the agent of SphereRoll3D-v2 (the axle tilt observed; distilled from the
  3D follower, then fine-tuned with PPO), on that env only;
- ``RPPO-3D-tilt``: the LSTM agent of SphereRoll3D-v2 (distilled from the 3D follower with
  memory, fine-tuned with sb3-contrib's RecurrentPPO, then refined near the path by DAgger),
  on that env only.

The agents know only the paper's robot: with other ``params`` they have no version.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from agents.shipped import find_pretrained
from baselines.catalog import CONTROLLERS, make_controller
from sphere_env.params import SphereParams, as_params

__all__ = [
    "AGENT_ALGO",
    "AGENT_ENV",
    "AGENT_NAME",
    "CLASSICAL",
    "LEARNED",
    "MPC_MIN_DT",
    "POLICIES",
    "TEST_TUNED",
    "load_factory",
    "make_policy",
]

CLASSICAL = CONTROLLERS
#: Tuned on a test task (the paper circle): shown, never the classical reference.
TEST_TUNED = ("LQR-circle",)
LEARNED = ("PPO", "SAC", "TQC", "TQC-SBX", "PPO-3D", "PPO-3D-tilt", "RPPO-3D-tilt")
#: The one env each 3D-only agent drives.
AGENT_ENV = {
    "PPO-3D": "SphereRoll3D-v1",
    "PPO-3D-tilt": "SphereRoll3D-v2",
    "RPPO-3D-tilt": "SphereRoll3D-v2",
}
#: The shipped files' algorithm name of each agent (``load_pretrained``'s ``algo``).
AGENT_ALGO = {
    "PPO": "ppo",
    "SAC": "sac",
    "TQC": "tqc",
    "TQC-SBX": "sbx_tqc",
    "PPO-3D": "ppo",
    "PPO-3D-tilt": "ppo",
    "RPPO-3D-tilt": "recurrent_ppo",
}
#: The studies' name of the decoupled envs' agents, by the shipped files' algorithm name.
AGENT_NAME = {AGENT_ALGO[name]: name for name in LEARNED if name not in AGENT_ENV}
POLICIES = CLASSICAL + LEARNED
#: Shortest control period (s) the studies run MPC at.
MPC_MIN_DT = 0.01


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


def make_policy(
    name: str,
    env_id: str,
    control_dt: float,
    params=None,
    *,
    pretrained_dir=None,
    custom=None,
):
    """The policy ``name`` for ``env_id`` at ``control_dt``, or None where it does not exist.

    Parameters
    ----------
    name : str
        One of :data:`POLICIES`, or a key of ``custom``.
    env_id : str
        The env it drives (it fixes a model-based controller's model).
    control_dt : float
        The env's control period (s).
    params : SphereParams or dict or None
        The robot the controllers are made for (default: the paper's).
    pretrained_dir : path, optional
        Where the agents are (default: the shipped ones).
    custom : mapping or sequence of (name, "module:function"), optional
        Further policies (:func:`load_factory`), called as ``function(env_id, control_dt)``.
    """
    if custom and name in dict(custom):
        return load_factory(dict(custom)[name])(env_id, control_dt)
    if name == "MPC" and control_dt < MPC_MIN_DT:
        return None
    if name in CLASSICAL:
        return make_controller(name, env_id, control_dt, params=params)
    if name not in LEARNED:
        raise ValueError(f"policy must be one of {POLICIES}, got {name!r}")
    if as_params(params) != SphereParams():  # the agents know only the paper's robot
        return None
    if name in AGENT_ENV:  # trained on the 3D robot: only on its env
        if env_id != AGENT_ENV[name]:
            return None
        return find_pretrained(AGENT_ALGO[name], env_id, control_dt, pretrained_dir)
    agent_env = "SphereRoll-v1" if env_id.startswith("SphereRoll3D") else env_id
    return find_pretrained(AGENT_ALGO[name], agent_env, control_dt, pretrained_dir)
