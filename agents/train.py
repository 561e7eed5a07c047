"""Train a PPO or SAC agent on SphereRoll: one readable script, CleanRL style.

Usage::

    python -m agents.train --algo ppo --env SphereRoll-v1 --task mixed --control-dt 0.1 \\
        --timesteps 2000000 --seed 0 --out runs/ppo_v1_0.1

Hyperparameters come from ``agents/hyperparams/{algo}.yml`` (rl-zoo style, keyed by env id)
and can be overridden with ``--hyperparams key=value ...`` (values parsed as YAML; dotted keys
reach into dicts, e.g. ``policy_kwargs.log_std_init=-1``). The run directory ``--out`` gets:

- ``run.json``: the arguments, the resolved hyperparameters, the command, steps and wall time;
- ``best_model.zip`` (+ ``best_vecnormalize.pkl``, ``best.json``): the best policy so far on a
  fixed set of evaluation episodes (EvalCallback);
- ``final_model.zip`` (+ ``final_vecnormalize.pkl``);
- ``checkpoints/``: model, VecNormalize statistics and (SAC) replay buffer every
  ``--checkpoint-freq`` steps; ``--resume`` goes on from the latest, so an interrupted run
  loses at most one interval;
- ``tb/`` with ``--tensorboard``.

``--export DIR`` writes the best policy as a shipped agent (``agents.pretrained``): torch
weights and JSON metadata, loadable without unpickling.

The same seed gives the same run (same env seeds, same torch and numpy generators, one torch
thread).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import re
import shlex
import sys
import time
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
)
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

from sphere_env.checks import choice
from sphere_env.cli import HelpFormatter

from .algos import ALGOS, algorithm
from .envs import TRAIN_TASKS, check_task, make_sb3_env
from .hyperparameters import (
    OWN_KEYS,
    action_scale,
    apply_overrides,
    load_hyperparams,
    resolve_hyperparams,
)

#: Offset of the training envs' reset seeds (``TRAIN_SEED_OFFSET + seed + i`` for sub-env i).
TRAIN_SEED_OFFSET = 1_000_000


@dataclass
class Args:
    """Command-line arguments of ``python -m agents.train``."""

    algo: str = field(metadata={"help": "ppo or sac"})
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


def _field_type(annotation) -> type:
    """The base type of a field annotation: ``float`` for ``float | None``."""
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return annotation
    return next(a for a in typing.get_args(annotation) if a is not type(None))


def build_parser() -> argparse.ArgumentParser:
    """An argparse parser with one ``--flag`` per field of :class:`Args`."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m agents.train",
        description=__doc__.split("\n\n")[0],
    )
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        kind = _field_type(typing.get_type_hints(Args)[f.name])
        kwargs: dict[str, Any] = {"help": f.metadata.get("help", "")}
        if kind is bool:
            kwargs.update(action=argparse.BooleanOptionalAction, default=f.default)
        elif typing.get_origin(kind) is list:
            kwargs.update(nargs="*", default=[], metavar=f.metadata.get("metavar", "KEY=VALUE"))
        else:
            kwargs["type"] = kind
            if f.default is dataclasses.MISSING:
                kwargs["required"] = True
            else:
                kwargs["default"] = f.default
        parser.add_argument(flag, **kwargs)
    return parser


def parse_args(argv: list[str] | None = None) -> Args:
    """Parse ``argv`` into :class:`Args`; ``ValueError`` names the first bad argument."""
    ns = build_parser().parse_args(argv)
    args = Args(**vars(ns))
    check_args(args)
    return args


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
        if args.algo != "ppo":
            raise ValueError(f"init_from works with algo='ppo' only, got algo={args.algo!r}")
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
    own, kwargs = resolve_hyperparams(hp, args.control_dt)
    return hp, own, kwargs


def check_hyperparam_keys(algo: str, hp: dict[str, Any]) -> None:
    """Every key is an agents.train setting or an argument of the algorithm's constructor."""
    import inspect

    allowed = set(OWN_KEYS) | set(inspect.signature(algorithm(algo).__init__).parameters)
    allowed -= {"self", "env", "seed", "device", "verbose", "tensorboard_log"}
    unknown = sorted(set(hp) - allowed)
    if unknown:
        raise ValueError(
            f"hyperparams keys must be settings of agents.train or arguments of {algo.upper()}: "
            f"unknown {unknown}; allowed {sorted(allowed)}"
        )


class VecRewardScale(VecEnvWrapper):
    """Reward shaping for training: ``scale * (r - control_dt * w * e^2)``.

    ``scale`` multiplies the env's reward (SAC's entropy bonus competes with the reward scale);
    ``squared_error_weight`` ``w`` (1/m) adds a penalty on the squared tracking error ``e``
    (``info["tracking_error"]``), which weighs large errors (the start from rest) more, as the
    RMS error does. Both default to no change.
    """

    def __init__(
        self,
        venv: VecEnv,
        scale: float = 1.0,
        squared_error_weight: float = 0.0,
        control_dt: float = 0.0,
    ):
        super().__init__(venv)
        self.scale = float(scale)
        self.squared_error_weight = float(squared_error_weight)
        self.control_dt = float(control_dt)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        if self.squared_error_weight:
            err = np.array([info.get("tracking_error", 0.0) for info in infos])
            rewards = rewards - self.control_dt * self.squared_error_weight * err**2
        return obs, (rewards * self.scale).astype(np.float32), dones, infos


class VecActionScale(VecEnvWrapper):
    """The agent's action ``a`` in [-1, 1] reaches the env as ``scale * a``.

    ``scale`` in (0, 1] shrinks the torque range the agent acts in (to ``scale * max_torque``):
    its random warm-up actions and its exploration noise shrink with it. Exported agents store
    ``action_scale`` and multiply their action by it.
    """

    def __init__(self, venv: VecEnv, scale: float = 1.0):
        super().__init__(venv)
        self.scale = float(scale)

    def reset(self):
        return self.venv.reset()

    def step_async(self, actions):
        self.venv.step_async(np.asarray(actions) * self.scale)

    def step_wait(self):
        return self.venv.step_wait()


def build_env(args: Args, own: dict, n_envs: int, gamma: float, training: bool) -> VecEnv:
    kwargs = env_kwargs(args, own)
    env = make_sb3_env(args.env, args.task, n_envs, control_dt=args.control_dt, **kwargs)
    scale = action_scale(own)
    if scale != 1.0:
        env = VecActionScale(env, scale)
    # Always wrapped, so that training and evaluation envs have the same wrappers (EvalCallback
    # syncs VecNormalize statistics through them).
    env = VecRewardScale(
        env, own.get("reward_scale", 1.0), own.get("squared_error_weight", 0.0), args.control_dt
    )
    normalize = own.get("normalize")
    if normalize:
        norm = dict(normalize) if isinstance(normalize, dict) else {}
        if not training:
            norm["norm_reward"] = False
        env = VecNormalize(env, gamma=gamma, training=training, **norm)
    return env


def init_from_agent(model, env: VecEnv, path: str) -> None:
    """Copy a shipped PPO agent's actor into ``model`` and its observation statistics into
    ``env``'s VecNormalize, frozen, for fine-tuning (the critic and the action noise start
    afresh): before the first update the model acts exactly as the agent.
    """
    from .pretrained import load_policy

    agent = load_policy(Path(path))
    if agent.algo != "ppo":
        raise ValueError(f"init_from must be a PPO agent, got a {agent.algo} agent ({path})")
    sources = [m for m in agent.actor if isinstance(m, torch.nn.Linear)]
    policy = model.policy
    targets = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    targets.append(policy.action_net)
    shapes = [tuple(m.weight.shape) for m in sources]
    if shapes != [tuple(m.weight.shape) for m in targets]:
        raise ValueError(
            f"init_from's actor has layers {shapes}, the model's "
            f"{[tuple(m.weight.shape) for m in targets]}: use the same policy net_arch"
        )
    with torch.no_grad():
        for src, dst in zip(sources, targets, strict=True):
            dst.weight.copy_(src.weight)
            dst.bias.copy_(src.bias)
    norm = agent.metadata.get("obs_norm")
    while not isinstance(env, VecNormalize) and isinstance(env, VecEnvWrapper):
        env = env.venv
    if isinstance(env, VecNormalize) and norm is not None:
        env.obs_rms.mean = np.asarray(norm["mean"], dtype=np.float64)
        env.obs_rms.var = np.asarray(norm["var"], dtype=np.float64)
        # Frozen: running statistics would drift with the new env's observations and change
        # what the copied actor sees (so rewards are not normalized either).
        env.training = False


class CriticWarmup(BaseCallback):
    """Train only PPO's critic for the first ``steps`` env steps (the actor's grads are off),
    so that a copied actor is not moved by the advantages of an untrained critic.
    """

    def __init__(self, steps: int):
        super().__init__()
        self.steps = int(steps)

    def _actor_parameters(self):
        policy = self.model.policy
        yield from policy.mlp_extractor.policy_net.parameters()
        yield from policy.action_net.parameters()
        yield policy.log_std

    def _set(self, trainable: bool) -> None:
        for param in self._actor_parameters():
            param.requires_grad_(trainable)

    def _on_training_start(self) -> None:
        self._set(False)

    def _on_rollout_end(self) -> None:
        # called before each update: the actor trains once the warm-up steps have run
        self._set(self.num_timesteps > self.steps)

    def _on_step(self) -> bool:
        return True


class FixedSeedEvalCallback(EvalCallback):
    """EvalCallback on the same evaluation episodes every time (eval env reseeded first).

    It also stores VecNormalize statistics and ``best.json`` beside ``best_model.zip``.
    """

    def __init__(self, *args, eval_seed: int, **kwargs):
        super().__init__(*args, **kwargs)
        self.eval_seed = eval_seed

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.eval_seed)
        return super()._on_step()


class SaveBestExtras(BaseCallback):
    """Called on a new best model: save VecNormalize statistics and ``best.json``."""

    def __init__(self, out: Path):
        super().__init__()
        self.out = out

    def _on_step(self) -> bool:
        env = self.model.get_vec_normalize_env()
        if env is not None:
            env.save(str(self.out / "best_vecnormalize.pkl"))
        parent = self.parent
        (self.out / "best.json").write_text(
            json.dumps(
                {"mean_reward": float(parent.best_mean_reward), "timesteps": self.num_timesteps}
            )
        )
        return True


def latest_checkpoint(ckpt_dir: Path) -> tuple[int, Path] | None:
    """``(steps, path)`` of the newest ``model_<steps>_steps.zip`` in ``ckpt_dir``."""
    found = []
    for path in ckpt_dir.glob("model_*_steps.zip"):
        match = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match.group(1)), path))
    return max(found) if found else None


def whole_batches(total: int, n_envs: int, algo: str, kwargs: dict[str, Any]) -> int:
    """``total`` rounded up to what the algorithm collects at once (PPO: whole rollouts of
    ``n_steps * n_envs`` steps, SB3's default ``n_steps`` 2048; SAC: one step of every env), so
    the run, its progress bar and its record agree. Says so when it rounds."""
    batch = int(kwargs.get("n_steps", 2048)) * n_envs if algo == "ppo" else n_envs
    rounded = -(-total // batch) * batch
    if rounded != total:
        print(
            f"timesteps {total} rounded up to {rounded}: whole batches of {batch} steps",
            file=sys.stderr,
        )
    return rounded


def seed_everything(seed: int, threads: int) -> None:
    torch.set_num_threads(threads)
    set_random_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)


# -- main -----------------------------------------------------------------------------------
def train(
    args: Args,
    command: str | None = None,
    callbacks: list[BaseCallback] | None = None,
    after_eval: BaseCallback | None = None,
) -> dict[str, Any]:
    """Run one training; returns the run record also written to ``OUT/run.json``.

    ``command`` is recorded as the training command (default: built from ``args``);
    ``callbacks`` are added to the evaluation and checkpoint callbacks; ``after_eval`` is called
    after every evaluation (its ``parent`` is the EvalCallback, returning False stops training).
    """
    check_args(args)
    start = time.time()
    hp, own, kwargs = hyperparams_of(args)
    seed_everything(args.seed, args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ckpt_dir = out / "checkpoints"
    n_envs = int(args.n_envs or own.get("n_envs", 1))
    requested = int(args.timesteps or float(own.get("n_timesteps", 1e5)))
    total = whole_batches(requested, n_envs, args.algo, kwargs)
    gamma = kwargs.get("gamma", 0.99)
    algo_cls = algorithm(args.algo)

    env = build_env(args, own, n_envs, gamma, training=True)
    record_path = out / "run.json"
    record: dict[str, Any] = {}
    resumed_from = latest_checkpoint(ckpt_dir) if args.resume else None
    if args.resume and record_path.exists():
        record = json.loads(record_path.read_text())
    if resumed_from is not None:
        steps, path = resumed_from
        vecnorm = ckpt_dir / f"model_vecnormalize_{steps}_steps.pkl"
        if isinstance(env, VecNormalize) and vecnorm.exists():
            env = VecNormalize.load(str(vecnorm), env.venv)
        model = algo_cls.load(str(path), env=env, device="cpu")
        buffer = ckpt_dir / f"model_replay_buffer_{steps}_steps.pkl"
        if hasattr(model, "replay_buffer") and buffer.exists():
            model.load_replay_buffer(str(buffer))
        model.set_random_seed(args.seed + steps)
    else:
        model = algo_cls(
            own.get("policy", "MlpPolicy"),
            env,
            seed=args.seed,
            device="cpu",
            verbose=args.verbose,
            tensorboard_log=str(out / "tb") if args.tensorboard else None,
            **kwargs,
        )
        if args.init_from is not None:
            init_from_agent(model, env, args.init_from)
    # Training tasks from env reset seeds disjoint from every evaluation's (the benchmark's
    # 0-9, the evaluation callback's 10_000 + seed): sub-env i resets with offset + seed + i.
    env.seed(TRAIN_SEED_OFFSET + args.seed + (0 if resumed_from is None else resumed_from[0]))
    done_steps = model.num_timesteps

    eval_env = build_env(args, own, 3, gamma, training=False)
    callbacks = list(callbacks or [])
    if args.critic_warmup > 0 and resumed_from is None:
        callbacks.append(CriticWarmup(args.critic_warmup))
    if args.eval_freq > 0:
        eval_cb = FixedSeedEvalCallback(
            eval_env,
            eval_seed=10_000 + args.seed,
            n_eval_episodes=args.eval_episodes,
            eval_freq=max(1, args.eval_freq // n_envs),
            best_model_save_path=str(out),
            log_path=str(out),
            deterministic=True,
            callback_on_new_best=SaveBestExtras(out),
            callback_after_eval=after_eval,
            verbose=0,
        )
        best_json = out / "best.json"
        if args.resume and best_json.exists():
            eval_cb.best_mean_reward = json.loads(best_json.read_text())["mean_reward"]
        callbacks.append(eval_cb)
    if args.checkpoint_freq > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(1, args.checkpoint_freq // n_envs),
                save_path=str(ckpt_dir),
                name_prefix="model",
                save_replay_buffer=True,
                save_vecnormalize=True,
            )
        )
    if command is None:
        command = command_line(args)
    remaining = max(0, total - done_steps)
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=resumed_from is None,
            progress_bar=args.progress,
            tb_log_name=args.algo,
        )
    model.save(str(out / "final_model.zip"))
    if isinstance(model.get_env(), VecNormalize):
        model.get_env().save(str(out / "final_vecnormalize.pkl"))
    if not (out / "best_model.zip").exists():  # no evaluation ran: the final model is the best
        model.save(str(out / "best_model.zip"))
        if isinstance(model.get_env(), VecNormalize):
            model.get_env().save(str(out / "best_vecnormalize.pkl"))

    wall = time.time() - start
    sessions = record.get("sessions", [])
    sessions.append(
        {
            "from_steps": done_steps,
            "to_steps": model.num_timesteps,
            "wall_time_s": round(wall, 1),
            "resumed": resumed_from is not None,
        }
    )
    record = {
        "args": dataclasses.asdict(args),
        "command": record.get("command", command),
        "hyperparams": hp,
        "gamma": gamma,
        "n_envs": n_envs,
        "timesteps": int(model.num_timesteps),
        "seed": args.seed,
        "wall_time_s": round(sum(s["wall_time_s"] for s in sessions), 1),
        "sessions": sessions,
        "torch_threads": torch.get_num_threads(),
    }
    record_path.write_text(json.dumps(record, indent=2))
    env.close()
    eval_env.close()
    if args.export:
        from .pretrained import export_run

        export_run(out, args.export)
    return record


def command_line(args: Args) -> str:
    """The ``python -m agents.train`` command that gives ``args``."""
    parts = ["python -m agents.train"]
    for f in dataclasses.fields(Args):
        value = getattr(args, f.name)
        flag = "--" + f.name.replace("_", "-")
        if f.default is not dataclasses.MISSING and value == f.default:
            continue
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + flag[2:])
        elif isinstance(value, list):
            parts += [flag, *(shlex.quote(v) for v in value)] if value else []
        elif value is not None:
            parts += [flag, shlex.quote(str(value))]
    return " ".join(parts)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        args = parse_args(argv)
    except ValueError as exc:
        build_parser().error(str(exc))
    record = train(args, "python -m agents.train " + " ".join(shlex.quote(a) for a in argv))
    print(json.dumps({k: record[k] for k in ("timesteps", "wall_time_s", "seed")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
