"""What the benchmark runs: envs, tasks, robustness conditions, and their checks."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sphere_env.config import EnvConfig, substeps

from ..common.policies import AGENT_ENV, POLICIES, load_factory

ENVS = ("SphereRoll-v0", "SphereRoll-v1", "SphereRoll3D-v0", "SphereRoll3D-v1")
#: The policies that drive one of the benchmark's envs (the SphereRoll3D-v2 agent is judged by
#: ``studies.follower3d``, on its own env).
BENCHMARK_POLICIES = tuple(p for p in POLICIES if AGENT_ENV.get(p, ENVS[0]) in ENVS)
TASKS = ("step", "line", "circle", "paper_circle")
CONDITIONS = {
    "nominal": {},
    "mass+20%": {"params": {"sphere_mass": 3.6, "pendulum_mass": 2.4}},
    "mass-20%": {"params": {"sphere_mass": 2.4, "pendulum_mass": 1.6}},
    "disturbance": {"disturbance_torque": (0.1, 0.1)},
    "obs_noise": {"observation_noise": 0.005},
    # both masses drawn anew per episode within +-20 % (domain randomization)
    "randomized": {"randomize": {"sphere_mass": 0.2, "pendulum_mass": 0.2}},
}


@dataclass
class Config:
    """What to run. Defaults: the full benchmark (a few minutes on 2 cores)."""

    envs: tuple[str, ...] = ENVS
    control_dts: tuple[float, ...] = (0.001, 0.1, 0.15)
    tasks: tuple[str, ...] = TASKS
    policies: tuple[str, ...] = BENCHMARK_POLICIES
    seeds: tuple[int, ...] = (0, 1, 2)
    #: Robustness conditions, each run on these envs, control periods and tasks.
    conditions: tuple[str, ...] = (
        "mass+20%",
        "mass-20%",
        "disturbance",
        "obs_noise",
        "randomized",
    )
    robust_envs: tuple[str, ...] = ("SphereRoll-v0", "SphereRoll-v1")
    robust_dts: tuple[float, ...] = (0.1, 0.15)
    robust_tasks: tuple[str, ...] = ("step", "paper_circle")
    plots: bool = True
    pretrained_dir: str | None = None
    #: Episodes per random task in the training-seed study (:mod:`studies.benchmark.seeds`);
    #: 0: none.
    seed_episodes: int = 10
    #: The verdict (:mod:`studies.benchmark.verdict`): every family on the test tasks
    #: (``seed_episodes`` episodes per task) under every condition, with rliable's statistics.
    verdict: bool = True
    #: Optimal-tracking references (:mod:`studies.limit`): an ``optimal.json`` path, or
    #: None for the shipped ones.
    optimal_file: str | None = None
    #: The user's own policies: ``(name, "module:function")``, the function called as
    #: ``function(env_id, control_dt)`` returning a policy with ``predict`` (or None).
    custom: tuple[tuple[str, str], ...] = ()


QUICK = Config(
    envs=("SphereRoll-v1",),
    control_dts=(0.1,),
    tasks=("step", "paper_circle"),
    seeds=(0,),
    conditions=("disturbance",),
    robust_envs=("SphereRoll-v1",),
    robust_dts=(0.1,),
    robust_tasks=("paper_circle",),
    seed_episodes=0,
    verdict=False,
)


def _check_choice(values, allowed, name):
    for value in values:
        if value not in allowed:
            raise ValueError(f"{name} must be drawn from {tuple(allowed)}, got {value!r}")


def check_config(cfg: Config) -> None:
    _check_choice(cfg.envs, ENVS, "envs")
    _check_choice(cfg.robust_envs, ENVS, "robust_envs")
    _check_choice(cfg.tasks, TASKS, "tasks")
    _check_choice(cfg.robust_tasks, TASKS, "robust_tasks")
    custom = dict(cfg.custom)
    for name, spec in custom.items():
        if name in POLICIES:
            raise ValueError(f"policy names must differ from the built-in {POLICIES}, got {name!r}")
        load_factory(spec)
    _check_choice(cfg.policies, (*POLICIES, *custom), "policies")
    _check_choice(cfg.conditions, tuple(CONDITIONS), "conditions")
    for dt in (*cfg.control_dts, *cfg.robust_dts):
        if not (isinstance(dt, (int, float)) and dt > 0 and math.isfinite(dt)):
            raise ValueError(f"control_dts must be times in (0, inf) s, got {dt!r}")
        substeps(dt, EnvConfig.physics_dt)  # a whole number of physics steps, or ValueError
    if not cfg.seeds:
        raise ValueError("seeds must hold at least one seed")
    for seed in cfg.seeds:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seeds must be integers >= 0, got {seed!r}")
    if not (isinstance(cfg.seed_episodes, int) and cfg.seed_episodes >= 0):
        raise ValueError(f"seed_episodes must be an integer >= 0, got {cfg.seed_episodes!r}")
