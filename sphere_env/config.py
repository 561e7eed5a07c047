"""The settings every SphereRoll env shares, checked once: :class:`EnvConfig`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

from . import checks
from .dynamics import max_physics_dt
from .params import SphereParams, as_params
from .trajectories import Circle, as_trajectory

__all__ = ["EnvConfig", "ConfiguredEnv", "DEFAULT_EPISODE_TIME", "check_render_mode"]

#: Default episode length per task, s (``CUSTOM`` for a path given as a callable).
DEFAULT_EPISODE_TIME = {"step": 10.0, "line": 10.0, "circle": 20.0}
CUSTOM_EPISODE_TIME = 10.0


def substeps(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control step; ``control_dt`` must be a whole multiple of ``physics_dt``."""
    ratio = control_dt / physics_dt
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(
            f"control_dt must be a whole multiple (>= 1) of physics_dt={physics_dt} s, "
            f"got control_dt={control_dt} s (ratio {ratio:.12g})"
        )
    return n


#: The plant parameters domain randomization may vary.
RANDOMIZABLE = ("sphere_mass", "pendulum_mass", "pendulum_length")


def _check_randomize(value) -> dict | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ValueError(f"randomize must be a dict {{field: r}} or None, got {value!r}")
    out = {}
    for name, r in value.items():
        if name not in RANDOMIZABLE:
            raise ValueError(f"randomize keys must be drawn from {RANDOMIZABLE}, got {name!r}")
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not 0.0 <= r <= 0.5:
            raise ValueError(f"randomize[{name!r}] must be in [0, 0.5], got {r!r}")
        out[name] = float(r)
    return out or None


def _default_episode_time(task) -> float:
    if isinstance(task, str):
        return DEFAULT_EPISODE_TIME[task]
    if isinstance(task, Circle):
        return DEFAULT_EPISODE_TIME["circle"]
    return CUSTOM_EPISODE_TIME


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Task, timing, plant and reward settings of a SphereRoll env, validated on construction.

    Every field holds its canonical form after construction (``params`` a ``SphereParams``,
    ``episode_time`` a float, ``disturbance_torque`` a tuple of floats). A bad value raises
    ``ValueError`` naming it.

    Parameters
    ----------
    task : {"step", "line", "circle"} or callable
        A randomized task or a path ``traj(t) -> (position, velocity, acceleration)``.
    control_dt, physics_dt : float
        Control period and RK4 (or MuJoCo) step in s; ``control_dt`` must be a whole multiple
        of ``physics_dt``, and ``physics_dt`` at most ``dynamics.max_physics_dt(params)``
        (0.2 / omega_p, 0.020 s for the paper's robot), where RK4 stays accurate.
    episode_time : float or None
        Episode length in s, rounded up to whole control steps; ``None``: 10 s for steps,
        lines and custom paths, 20 s for circles.
    params : SphereParams, dict or None
        The plant's parameters (``None``: the paper's).
    error_weight, effort_weight : float
        Reward weights, in ``[0, inf)``.
    disturbance_torque : length-2
        Constant torque (N m) added to the motor torques.
    observation_noise : float
        Standard deviation of Gaussian noise added to every observation entry, ``[0, inf)``.
    randomize : dict or None
        Domain randomization: ``{field: r}`` for fields of :data:`RANDOMIZABLE`, each ``r`` in
        ``[0, 0.5]``. At every reset the plant's field is ``params.field * U(1 - r, 1 + r)``,
        drawn from the env's (sub-env's) own generator after the task; the values are in
        ``info["param_<field>"]``. Default None: the nominal plant.

    Attributes
    ----------
    substeps : int
        Physics steps per control step.
    max_steps : int
        Control steps per episode.
    """

    task: str | Callable = "step"
    control_dt: float = 0.01
    physics_dt: float = 0.001
    episode_time: float | None = None
    params: SphereParams | dict | None = None
    error_weight: float = 1.0
    effort_weight: float = 0.01
    disturbance_torque: tuple[float, float] = (0.0, 0.0)
    observation_noise: float = 0.0
    randomize: dict | None = None
    substeps: int = dataclasses.field(init=False)
    max_steps: int = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        task = as_trajectory(self.task)
        params = as_params(self.params)
        control_dt = checks.positive_time(self.control_dt, "control_dt")
        physics_dt = checks.positive_time(self.physics_dt, "physics_dt")
        limit = max_physics_dt(params)
        if physics_dt > limit:
            raise ValueError(
                f"physics_dt must be in (0, {limit:.4g}] s for these params (a fifth of the "
                f"pendulum's 1 / omega_p, where RK4 stays accurate), got {physics_dt!r}"
            )
        n_sub = substeps(control_dt, physics_dt)
        episode_time = self.episode_time
        if episode_time is None:
            episode_time = _default_episode_time(task)
        episode_time = checks.positive_time(episode_time, "episode_time")
        values = {
            "task": task,
            "params": params,
            "control_dt": control_dt,
            "physics_dt": physics_dt,
            "substeps": n_sub,
            "episode_time": episode_time,
            "max_steps": max(1, math.ceil(episode_time / control_dt - 1e-9)),
            "error_weight": checks.nonnegative(self.error_weight, "error_weight"),
            "effort_weight": checks.nonnegative(self.effort_weight, "effort_weight"),
            "disturbance_torque": tuple(
                float(v) for v in checks.vec2(self.disturbance_torque, "disturbance_torque", "N m")
            ),
            "observation_noise": checks.nonnegative(self.observation_noise, "observation_noise"),
            "randomize": _check_randomize(self.randomize),
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """An :class:`EnvConfig` from an env's keyword arguments; unknown names are refused."""
        allowed = [f.name for f in dataclasses.fields(cls) if f.init]
        unknown = sorted(set(kwargs) - set(allowed))
        if unknown:
            raise ValueError(f"unknown env argument(s) {unknown}; allowed are {allowed}")
        return cls(**kwargs)


class ConfiguredEnv:
    """Mixin: an env's ``config`` fields read as its own attributes (``env.control_dt``, ...)."""

    config: EnvConfig

    @property
    def weights(self) -> tuple[float, float]:
        """``(error_weight, effort_weight)``."""
        return self.config.error_weight, self.config.effort_weight


for _field in dataclasses.fields(EnvConfig):
    setattr(
        ConfiguredEnv,
        _field.name,
        property(lambda self, _name=_field.name: getattr(self.config, _name)),
    )


def check_render_mode(value, allowed) -> str | None:
    """Return ``value`` if it is ``None`` or one of ``allowed``, else raise ``ValueError``."""
    if value is not None and value not in allowed:
        raise ValueError(f"render_mode must be one of {list(allowed)} or None, got {value!r}")
    return value
