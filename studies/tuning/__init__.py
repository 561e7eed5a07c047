"""Tuning of the classical controllers on the training distribution only.

``python -m studies.tuning --out DIR`` runs one Optuna TPE study (fixed sampler seed) per env,
control period and controller family and writes the best values, with the budget spent, as
``DIR/ct.json``, ``DIR/lqr.json`` and ``DIR/mpc.json`` (the layout of ``baselines/tuned/``).

The objective (:func:`training_score`, minimized) is the mean over the training episodes of the
penalized RMS tracking error (:func:`penalized_rms`; a failed episode scores 1-2 m): random
``step``, ``line`` and ``circle`` tasks at the env reset seeds :data:`TRAIN_SEEDS` (disjoint
from the benchmark's evaluation seeds 0-9), each on the nominal plant and on plants drawn by the
env's ``randomize`` option (:data:`RANDOMIZE`). No test task (the benchmark's evaluation
seeds, the paper circle, the robustness conditions) is ever run here.

This package imports only ``sphere_env``, ``baselines``, ``gymnasium``, ``numpy`` and ``optuna``.
"""

from . import classical
from .classical import *  # noqa: F403  (the package's interface is the module's)

__all__ = classical.__all__
