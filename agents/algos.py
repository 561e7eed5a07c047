"""The algorithms and activation functions the agents use, by name: one table for training,
export and loading."""

from __future__ import annotations

from torch import nn

from sphere_env.checks import choice

__all__ = ["ALGOS", "ACTIVATIONS", "SQUASH", "algorithm", "activation", "activation_name"]

#: Algorithm names (stable-baselines3 classes, sb3-contrib's RecurrentPPO: see :func:`algorithm`).
ALGOS = ("ppo", "sac", "recurrent_ppo")
#: How each algorithm turns the actor's output into an action in [-1, 1].
SQUASH = {"ppo": "clip", "sac": "tanh", "recurrent_ppo": "clip"}
ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


def algorithm(name: str):
    """The stable-baselines3 (or sb3-contrib) class of ``name``, imported on first use."""
    name = choice(name, "algo", ALGOS)
    if name == "recurrent_ppo":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError as exc:
            raise ValueError(
                "algo 'recurrent_ppo' needs sb3-contrib: pip install -e '.[recurrent]'"
            ) from exc
        return RecurrentPPO
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[name]


def activation(name: str) -> type[nn.Module]:
    """The torch module class of an activation name."""
    return ACTIVATIONS[choice(name, "activation_fn", tuple(ACTIVATIONS))]


def activation_name(module: type[nn.Module]) -> str:
    """The name of a torch activation class of :data:`ACTIVATIONS`."""
    for name, cls in ACTIVATIONS.items():
        if module is cls:
            return name
    raise ValueError(f"activation_fn must be one of {tuple(ACTIVATIONS)}, got {module!r}")
