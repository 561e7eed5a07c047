"""The algorithms and activation functions the agents use, by name: one table for training,
export and loading."""

from __future__ import annotations

from torch import nn

from sphere_env.checks import choice

__all__ = [
    "ALGOS",
    "ACTIVATIONS",
    "SBX",
    "SQUASH",
    "algorithm",
    "activation",
    "activation_name",
    "base_algo",
    "jax_activation",
]

#: Algorithm names (stable-baselines3 classes, sb3-contrib's RecurrentPPO and TQC, SBX's SAC
#: and TQC: see :func:`algorithm`).
ALGOS = ("ppo", "sac", "recurrent_ppo", "tqc", "sbx_sac", "sbx_tqc")
#: How each algorithm turns the actor's output into an action in [-1, 1].
SQUASH = {
    "ppo": "clip",
    "sac": "tanh",
    "recurrent_ppo": "clip",
    "tqc": "tanh",
    "sbx_sac": "tanh",
    "sbx_tqc": "tanh",
}
#: The algorithms that sb3-contrib provides (the ``recurrent`` extra installs it).
CONTRIB = {"recurrent_ppo": "RecurrentPPO", "tqc": "TQC"}
#: The algorithms that SBX provides (JAX; the ``sbx`` extra installs it), and the algorithm
#: each reimplements, whose default hyperparameter file and search space it shares.
SBX = {"sbx_sac": "SAC", "sbx_tqc": "TQC"}
ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


def base_algo(name: str) -> str:
    """The algorithm ``name`` implements: ``"tqc"`` for SBX's ``"sbx_tqc"``, else ``name``."""
    return SBX[name].lower() if name in SBX else name


def algorithm(name: str):
    """The stable-baselines3 (or sb3-contrib, or SBX) class of ``name``, imported on first use."""
    name = choice(name, "algo", ALGOS)
    if name in SBX:
        try:
            import sbx
        except ImportError as exc:
            raise ValueError(f"algo {name!r} needs SBX: pip install -e '.[sbx]'") from exc
        return getattr(sbx, SBX[name])
    if name in CONTRIB:
        try:
            import sb3_contrib
        except ImportError as exc:
            raise ValueError(
                f"algo {name!r} needs sb3-contrib: pip install -e '.[recurrent]'"
            ) from exc
        return getattr(sb3_contrib, CONTRIB[name])
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[name]


def activation(name: str) -> type[nn.Module]:
    """The torch module class of an activation name."""
    return ACTIVATIONS[choice(name, "activation_fn", tuple(ACTIVATIONS))]


def jax_activation(name: str):
    """The flax function of an activation name (SBX's networks take functions, not classes)."""
    import flax.linen

    return getattr(flax.linen, choice(name, "activation_fn", tuple(ACTIVATIONS)))


def activation_name(module: type[nn.Module]) -> str:
    """The name of a torch activation class of :data:`ACTIVATIONS`."""
    for name, cls in ACTIVATIONS.items():
        if module is cls:
            return name
    raise ValueError(f"activation_fn must be one of {tuple(ACTIVATIONS)}, got {module!r}")
