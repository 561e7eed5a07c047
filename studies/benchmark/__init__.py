"""Benchmark every policy on every task, model and control period: ``python -m studies.benchmark``.

Policies: those of :mod:`studies.common.policies` (classical controllers and the shipped agents).
Both tuned controllers were tuned on the paper circle itself; the RL agents were not (they
train on random tasks). RL agents exist only at 0.1 and 0.15 s.

Tasks: ``step``, ``line``, ``circle`` (random instances of the env's tasks, one per seed, the same
for every policy) and ``paper_circle`` (:data:`sphere_env.trajectories.PAPER_CIRCLE`, from rest at
its start point). Robustness conditions (the plant differs, the controllers do not):
``mass+20%`` and ``mass-20%`` (shell and pendulum masses), ``disturbance`` (a constant 0.1 N m on
both motor axes), ``obs_noise`` (Gaussian, std 0.005 in observation units: 5 mm, 5 mm/s, ...),
``randomized`` (both masses drawn per episode within +-20 %, ``randomize=``).

Metrics (``baselines.metrics``): RMS and maximum tracking error over the episode (sampled at the
control instants, t = 0 included), control effort and peak torque, and for ``step`` the rise time,
overshoot and 2 % settling time of the distance covered towards the target. Everything goes into
``--out`` (default ``runs/benchmark``; the figures in the docs are ``--out docs/benchmark``):
``results.csv`` (one row per episode), ``summary.csv``
(mean and worst over seeds), ``results.json`` (configuration, rows, summary), the plots
``paths.png``, ``step_responses.png``, ``errors.png``, and, where agents of several training
seeds exist, the training-seed study (:mod:`studies.benchmark.seeds`) in ``seeds.md`` and
``seeds.json``.
"""

from .cli import main
from .config import CONDITIONS, ENVS, QUICK, TASKS, Config, check_config
from .grid import grid_cells, run, summarize

__all__ = [
    "CONDITIONS",
    "ENVS",
    "QUICK",
    "TASKS",
    "Config",
    "check_config",
    "grid_cells",
    "main",
    "run",
    "summarize",
]
