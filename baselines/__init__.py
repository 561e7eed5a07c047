"""Classical baselines for SphereRoll, as policies with Stable-Baselines3's ``predict``.

- :class:`ComputedTorquePD`: the paper's feedback-linearizing PD (Sec. IV.A, eqs. 40-42);
- :class:`FuzzyPD`: the paper's PD-type fuzzy controller in the same loop (Sec. IV.B, Table II);
- :class:`LQR`: a discrete-time LQR per axis, which also works on the corrected model (v1);
- :class:`MPC`: linear model predictive control per axis, the torque bound a hard constraint;
- :class:`PathFollower3D`: a path follower for the full 3D robot (SphereRoll3D-v1), which
  steers by tilting its axle;
- :func:`optimal_tracking`: the best open-loop torques for one episode (CasADi and IPOPT), the
  limit no policy can beat.

:mod:`sphere_env.rollout` runs episodes (:func:`rollout`, :func:`rollout_vector`),
:mod:`baselines.metrics` holds the step, tracking and torque metrics,
:mod:`baselines.catalog` makes every controller by name;
``python -m studies.reproduce`` reproduces the paper's Section V.

Example
-------
>>> import gymnasium as gym, sphere_env, baselines
>>> env = gym.make("SphereRoll-v1", task=sphere_env.trajectories.Step((0.2, 0.1)))
>>> policy = baselines.LQR(control_dt=env.unwrapped.control_dt)
>>> record = baselines.rollout(env, policy, seed=0)
"""

from sphere_env.rollout import rollout, rollout_vector

from .computed_torque import ComputedTorquePD
from .follower3d import PathFollower3D
from .fuzzy import FuzzyPD
from .lqr import LQR
from .metrics import step_metrics, summarize, torque_metrics, tracking_metrics
from .mpc import MPC
from .trajopt import optimal_tracking

__all__ = [
    "ComputedTorquePD",
    "FuzzyPD",
    "LQR",
    "MPC",
    "PathFollower3D",
    "optimal_tracking",
    "rollout",
    "rollout_vector",
    "step_metrics",
    "summarize",
    "torque_metrics",
    "tracking_metrics",
]
