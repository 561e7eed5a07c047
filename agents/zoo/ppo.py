"""rl-zoo3 PPO hyperparameters (``--conf-file agents.zoo.ppo``)."""

from . import load

hyperparams = load("ppo")
