"""SphereRoll: Gymnasium environments of a pendulum-driven spherical rolling robot.

``import sphere_env`` registers ``SphereRoll-v0`` (the paper's printed model),
``SphereRoll-v1`` (the corrected rolling model) and, with MuJoCo installed, the full 3D robot:
``SphereRoll3D-v0`` (ground-frame observation), ``SphereRoll3D-v1`` (heading frame) and
``SphereRoll3D-v2`` (v1 with the axle tilt observed).
"""

import importlib.util
import warnings

from gymnasium.envs.registration import register, registry

from . import trajectories
from .analysis import radius_of_curvature
from .config import EnvConfig
from .observation_reward import Obs
from .params import SphereParams
from .sphere_roll import SphereRollEnv

__all__ = [
    "EnvConfig",
    "SphereParams",
    "SphereRollEnv",
    "Obs",
    "radius_of_curvature",
    "trajectories",
]
__version__ = "0.1.0"


# The older ids are not deprecated: SphereRoll-v0 is the paper's printed model, SphereRoll3D-v0
# the ground-frame 3D robot and SphereRoll3D-v1 the heading-frame one without the tilt in its
# observation, kept on purpose next to their successors. Silence only Gymnasium's
# "out of date" notice for them.
warnings.filterwarnings("ignore", message=r".*SphereRoll(-v0|3D-v0|3D-v1) is out of date.*")

for _version in ("v0", "v1"):
    if f"SphereRoll-{_version}" not in registry:
        register(
            id=f"SphereRoll-{_version}",
            entry_point=f"sphere_env.registration:make_{_version}",
            vector_entry_point=f"sphere_env.registration:make_vec_{_version}",
        )

# The full 3D robot needs the optional [mujoco] extra.
if importlib.util.find_spec("mujoco") is not None and "SphereRoll3D-v0" not in registry:
    register(
        id="SphereRoll3D-v0",
        entry_point="sphere_env.robot3d:SphereRoll3DEnv",
        vector_entry_point="sphere_env.robot3d:SphereRoll3DVectorEnv",
    )
if importlib.util.find_spec("mujoco") is not None and "SphereRoll3D-v1" not in registry:
    register(
        id="SphereRoll3D-v1",
        entry_point="sphere_env.robot3d:SphereRoll3DEnv",
        vector_entry_point="sphere_env.robot3d:SphereRoll3DVectorEnv",
        kwargs={"frame": "heading"},
    )
if importlib.util.find_spec("mujoco") is not None and "SphereRoll3D-v2" not in registry:
    register(
        id="SphereRoll3D-v2",
        entry_point="sphere_env.robot3d:SphereRoll3DEnv",
        vector_entry_point="sphere_env.robot3d:SphereRoll3DVectorEnv",
        kwargs={"frame": "heading", "observe_tilt": True},
    )
