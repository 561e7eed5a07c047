"""SphereRoll3D: the full 3D robot in MuJoCo, the reference for the decoupled models.

Needs the optional extra ``pip install 'sphereroll[mujoco]'``; the rest of ``sphere_env`` never
imports MuJoCo. Three modules: :mod:`.mjcf` (the model, generated from
:class:`~sphere_env.params.SphereParams`), :mod:`.kinematics` (state conversion and the
observation kernel) and :mod:`.env` (the Gymnasium env). Works with mujoco 3.x and 4.x.
"""

from . import _headless  # noqa: F401  (chooses the GL backend before mujoco is imported)
from .env import SphereRoll3DEnv
from .kinematics import state_to_mujoco
from .mjcf import CONTACT, build_mjcf, build_model

__all__ = ["SphereRoll3DEnv", "build_mjcf", "build_model", "state_to_mujoco", "CONTACT"]
