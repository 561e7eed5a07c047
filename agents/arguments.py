"""The arguments of ``agents.train`` and their checks."""

from __future__ import annotations

import importlib.util
import inspect
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sphere_env.checks import choice

from .algos import ALGOS, SBX, algorithm
from .envs import TRAIN_TASKS, check_task, make_sb3_env
from .hyperparameters import OWN_KEYS, apply_overrides, load_hyperparams, resolve_hyperparams

__all__ = [
    "Args",
    "check_args",
    "check_hyperparam_keys",
    "env_kwargs",
    "hyperparams_of",
    "latest_checkpoint",
]


@dataclass
class Args:
    """Command-line arguments of ``python -m agents.train``."""

    algo: str = field(
        metadata={
            "help": "ppo, sac, recurrent_ppo, tqc (sb3-contrib), sbx_sac or sbx_tqc (SBX, JAX)"
        }
    )
    env: str = field(default="SphereRoll-v1", metadata={"help": "env id"})
    task: str = field(default="mixed", metadata={"help": f"one of {TRAIN_TASKS}"})
    control_dt: float = field(default=0.1, metadata={"help": "control period, s"})
    timesteps: int | None = field(
        default=None, metadata={"help": "total env steps (default: n_timesteps of the YAML)"}
    )
    seed: int = field(default=0, metadata={"help": "random seed"})
    out: str = field(default="runs/train", metadata={"help": "run directory"})
    hyperparams: list[str] = field(
        default_factory=list, metadata={"help": "overrides key=value (YAML values)"}
    )
    env_kwargs: list[str] = field(
        default_factory=list,
        metadata={
            "help": "env arguments key:value (YAML values), e.g. episode_time:15",
            "metavar": "KEY:VALUE",
        },
    )
    hyperparams_file: str | None = field(
        default=None, metadata={"help": "YAML file (default agents/hyperparams/<algo>.yml)"}
    )
    n_envs: int | None = field(default=None, metadata={"help": "override n_envs of the YAML"})
    eval_freq: int = field(
        default=50_000, metadata={"help": "env steps between evaluations (0: none)"}
    )
    eval_episodes: int = field(default=12, metadata={"help": "episodes per evaluation"})
    checkpoint_freq: int = field(
        default=100_000, metadata={"help": "env steps between checkpoints (0: none)"}
    )
    resume: bool = field(default=False, metadata={"help": "go on from the latest checkpoint"})
    overwrite: bool = field(
        default=False, metadata={"help": "train into an --out folder that holds a run"}
    )
    tensorboard: bool = field(default=False, metadata={"help": "TensorBoard logs in OUT/tb"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar"})
    export: str | None = field(
        default=None, metadata={"help": "write the best policy as a shipped agent into DIR"}
    )
    threads: int = field(default=1, metadata={"help": "torch threads"})
    init_from: str | None = field(
        default=None,
        metadata={"help": "PPO: start the actor and observation statistics from this agent (.pt)"},
    )
    critic_warmup: int = field(
        default=0,
        metadata={"help": "with --init-from: env steps that train only the critic"},
    )
    verbose: int = field(default=0, metadata={"help": "SB3 verbosity"})


def check_args(args: Args) -> None:
    """Raise ``ValueError`` naming the first bad argument."""
    choice(args.algo, "algo", ALGOS)
    check_task(args.task)
    if not (isinstance(args.control_dt, (int, float)) and args.control_dt > 0):
        raise ValueError(f"control_dt must be a time in (0, inf) s, got {args.control_dt!r}")
    if args.timesteps is not None and args.timesteps < 1:
        raise ValueError(f"timesteps must be an integer >= 1, got {args.timesteps!r}")
    for name in ("eval_freq", "checkpoint_freq"):
        if getattr(args, name) < 0:
            raise ValueError(f"{name} must be >= 0, got {getattr(args, name)!r}")
    if args.eval_episodes < 1:
        raise ValueError(f"eval_episodes must be >= 1, got {args.eval_episodes!r}")
    if args.critic_warmup < 0:
        raise ValueError(f"critic_warmup must be >= 0, got {args.critic_warmup!r}")
    if args.init_from is not None:
        if args.algo not in ("ppo", "recurrent_ppo"):
            raise ValueError(
                f"init_from works with algo 'ppo' or 'recurrent_ppo' only, got algo={args.algo!r}"
            )
        if not Path(args.init_from).is_file():
            raise ValueError(
                f"init_from must be a shipped agent's .pt file, got {args.init_from!r}"
            )
    if args.tensorboard and importlib.util.find_spec("tensorboard") is None:
        raise ValueError("tensorboard=True needs the tensorboard package (pip install tensorboard)")
    _, own, _ = hyperparams_of(args)
    # The env checks control_dt, env kwargs and the rest: build one and throw it away.
    make_sb3_env(
        args.env, args.task, 3, control_dt=args.control_dt, **env_kwargs(args, own)
    ).close()
    out = Path(args.out)
    if args.resume and latest_checkpoint(out / "checkpoints") is None:
        raise ValueError(
            f"resume needs a checkpoint in {out / 'checkpoints'}, found none "
            "(train with --checkpoint-freq > 0 first)"
        )
    if not args.resume and not args.overwrite and (out / "run.json").exists():
        raise ValueError(
            f"out={str(out)!r} holds a run already (run.json): pass --overwrite to replace it, "
            "--resume to go on with it, or another --out"
        )


def env_kwargs(args: Args, own: dict[str, Any] | None = None) -> dict[str, Any]:
    """``--env-kwargs key:value ...`` as a dict (values parsed as YAML, as rl-zoo3 reads them),
    with the env's ``randomize`` from the hyperparameter ``randomize`` of ``own`` if set there."""
    out: dict[str, Any] = {}
    for item in args.env_kwargs:
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ValueError(f"env_kwargs must be key:value items, got {item!r}")
        if key in ("task", "control_dt"):
            raise ValueError(f"env_kwargs must not set {key}: use --{key.replace('_', '-')}")
        out[key] = yaml.safe_load(value)
    if own and own.get("randomize") is not None:
        if "randomize" in out:
            raise ValueError(
                "randomize must be given once: as --env-kwargs randomize:... or as the "
                "hyperparameter randomize, not both"
            )
        out["randomize"] = own["randomize"]
    return out


def hyperparams_of(args: Args) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """``(hyperparameters, agents.train settings, algorithm keyword arguments)`` of a run: the
    YAML entry with the ``--hyperparams`` overrides, its keys checked."""
    hp = apply_overrides(
        load_hyperparams(args.algo, args.env, args.hyperparams_file), args.hyperparams
    )
    check_hyperparam_keys(args.algo, hp)
    own, kwargs = resolve_hyperparams(hp, args.control_dt, jax=args.algo in SBX)
    return hp, own, kwargs


def check_hyperparam_keys(algo: str, hp: dict[str, Any]) -> None:
    """Every key is an agents.train setting or an argument of the algorithm's constructor."""
    allowed = set(OWN_KEYS) | set(inspect.signature(algorithm(algo).__init__).parameters)
    allowed -= {"self", "env", "seed", "device", "verbose", "tensorboard_log"}
    unknown = sorted(set(hp) - allowed)
    if unknown:
        raise ValueError(
            f"hyperparams keys must be settings of agents.train or arguments of {algo.upper()}: "
            f"unknown {unknown}; allowed {sorted(allowed)}"
        )


def latest_checkpoint(ckpt_dir: Path) -> tuple[int, Path] | None:
    """``(steps, path)`` of the newest ``model_<steps>_steps.zip`` in ``ckpt_dir``."""
    found = []
    for path in ckpt_dir.glob("model_*_steps.zip"):
        match = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match.group(1)), path))
    return max(found) if found else None
