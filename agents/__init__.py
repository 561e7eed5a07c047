"""Reinforcement-learning agents for SphereRoll: training, shipped agents, benchmark.

- ``python -m agents.train``: train PPO or SAC (stable-baselines3), see :mod:`agents.train`;
- :func:`load_pretrained`: the shipped agents, deterministic policies with SB3-style
  ``predict``, stored as torch weights and JSON (no unpickling);
- ``python -m agents.benchmark``: every policy on every task, model and control period.
"""

from .pretrained import available, load_pretrained

__all__ = ["available", "load_pretrained"]
