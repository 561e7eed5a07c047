"""Reinforcement-learning agents for SphereRoll: training and shipped agents.

- ``python -m agents.train``: train PPO or SAC (stable-baselines3), or RecurrentPPO
  (sb3-contrib), see :mod:`agents.train`;
- :func:`load_pretrained`: the shipped agents, deterministic policies with SB3-style
  ``predict``, stored as torch weights and JSON (no unpickling).

The benchmark that compares them with the classical controllers is an application on top:
``python -m studies.benchmark``.
"""

from .shipped import available, load_pretrained

__all__ = ["available", "load_pretrained"]
