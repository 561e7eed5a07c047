"""Reproduce the paper's Section V (Figs. 4, 8-19) and the same cases on the corrected model.

``python -m studies.reproduce --out DIR`` (default ``runs/reproduce``; the docs' figures are
``--out docs/reproduce``) writes PNG figures,
``metrics.csv`` and ``metrics.md``. About a minute on two cores.

All runs use the env at a 1 ms control step (RK4 at 1 ms) and simulate a slower controller by
sample and hold (:func:`baselines.rollout` with ``hold``): physically the same as the env at the
longer ``control_dt`` (same RK4 steps, same held torques), but the error is also recorded
between the controller's samples, so metrics at 0.1 s and 0.15 s sampling are not flattered by
looking only at the sampling instants.
"""

from .cases import Case, build_cases, run_cases
from .cli import main

__all__ = ["Case", "build_cases", "main", "run_cases"]
