"""SphereRoll3D: the full 3D robot in MuJoCo, the reference for the decoupled models.

Needs the optional extra ``pip install 'sphereroll[mujoco]'``; the rest of ``sphere_env`` never
imports MuJoCo. The modules: :mod:`.mjcf` (the model, generated from
:class:`~sphere_env.params.SphereParams`), :mod:`.kinematics` (state conversion and the
observation kernel), :mod:`.env` (the Gymnasium env), :mod:`.scene` (its ``rgb_array``
frames) and :mod:`.vector` (its batched version, stepped on threads). Works with mujoco 3.x
and 4.x.
"""

from . import _headless  # noqa: F401  (chooses the GL backend before mujoco is imported)
from .env import SphereRoll3DEnv
from .kinematics import state_to_mujoco
from .mjcf import CONTACT, build_mjcf, build_model
from .vector import SphereRoll3DVectorEnv

__all__ = [
    "SphereRoll3DEnv",
    "SphereRoll3DVectorEnv",
    "build_mjcf",
    "build_model",
    "state_to_mujoco",
    "CONTACT",
]
