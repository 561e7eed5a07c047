"""rl-zoo3 SAC hyperparameters (``--conf-file agents.zoo.sac``)."""

from . import load

hyperparams = load("sac")
