"""SphereRoll: Gymnasium environments of a pendulum-driven spherical rolling robot.

``import sphere_env`` registers ``SphereRoll-v0`` (the paper's printed model) and
``SphereRoll-v1`` (the corrected rolling model).
"""

import importlib.util
import warnings

from gymnasium.envs.registration import register, registry

from . import trajectories
from .analysis import radius_of_curvature
from .config import EnvConfig
from .params import SphereParams
from .sphere_roll import SphereRollEnv
from .task import Obs

__all__ = [
    "EnvConfig",
    "SphereParams",
    "SphereRollEnv",
    "Obs",
    "radius_of_curvature",
    "trajectories",
]
__version__ = "0.1.0"

# v0 is not deprecated: it is the paper's printed model, kept on purpose next to the corrected
# v1. Silence only Gymnasium's "out of date" notice for it.
warnings.filterwarnings("ignore", message=r".*SphereRoll-v0 is out of date.*")

for _id, _model in (("SphereRoll-v0", "paper"), ("SphereRoll-v1", "rolling")):
    if _id not in registry:
        register(
            id=_id,
            entry_point="sphere_env.sphere_roll:SphereRollEnv",
            vector_entry_point="sphere_env.vector:SphereRollVectorEnv",
            kwargs={"model": _model},
        )

# The full 3D robot needs the optional [mujoco] extra.
if importlib.util.find_spec("mujoco") is not None and "SphereRoll3D-v0" not in registry:
    register(id="SphereRoll3D-v0", entry_point="sphere_env.robot3d:SphereRoll3DEnv")
