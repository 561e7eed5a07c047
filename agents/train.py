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

``--export DIR`` writes the best policy as a shipped agent (``agents.shipped``): torch
weights and JSON metadata, loadable without unpickling.

The same seed gives the same run (same env seeds, same torch and numpy generators, one torch
thread).
"""

from __future__ import annotations

import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from . import cli
from .algos import algorithm
from .arguments import Args, check_args, env_kwargs, hyperparams_of, latest_checkpoint
from .callbacks import FixedSeedEvalCallback, SaveBestExtras
from .envs import VecActionScale, VecRewardScale, make_sb3_env
from .finetune import CriticWarmup, init_from_agent
from .hyperparameters import action_curve, action_scale

__all__ = ["Args", "build_parser", "check_args", "hyperparams_of", "main", "parse_args", "train"]

#: Offset of the training envs' reset seeds (``TRAIN_SEED_OFFSET + seed + i`` for sub-env i).
TRAIN_SEED_OFFSET = 1_000_000


def build_parser():
    """The parser of ``python -m agents.train``: one ``--flag`` per field of :class:`Args`."""
    return cli.build_parser(Args, "python -m agents.train", __doc__.split("\n\n")[0])


def parse_args(argv: list[str] | None = None) -> Args:
    """Parse ``argv`` into :class:`Args`; ``ValueError`` names the first bad argument."""
    ns = build_parser().parse_args(argv)
    args = Args(**vars(ns))
    check_args(args)
    return args


def build_env(args: Args, own: dict, n_envs: int, gamma: float, training: bool) -> VecEnv:
    kwargs = env_kwargs(args, own)
    env = make_sb3_env(args.env, args.task, n_envs, control_dt=args.control_dt, **kwargs)
    scale = action_scale(own)
    if scale != 1.0:
        env = VecActionScale(env, scale, action_curve(own))
    # Always wrapped, so that training and evaluation envs have the same wrappers (EvalCallback
    # syncs VecNormalize statistics through them).
    env = VecRewardScale(
        env,
        own.get("reward_scale", 1.0),
        own.get("squared_error_weight", 0.0),
        args.control_dt,
        tilt_weight=own.get("tilt_weight", 0.0),
    )
    normalize = own.get("normalize")
    if normalize:
        norm = dict(normalize) if isinstance(normalize, dict) else {}
        if not training:
            norm["norm_reward"] = False
        env = VecNormalize(env, gamma=gamma, training=training, **norm)
    return env


def whole_batches(total: int, n_envs: int, algo: str, kwargs: dict[str, Any]) -> int:
    """``total`` rounded up to what the algorithm collects at once (PPO: whole rollouts of
    ``n_steps * n_envs`` steps, SB3's default ``n_steps`` 2048, RecurrentPPO's 128; SAC: one
    step of every env), so the run, its progress bar and its record agree. Says so when it
    rounds."""
    default_rollout = {"ppo": 2048, "recurrent_ppo": 128}
    if algo in default_rollout:
        batch = int(kwargs.get("n_steps", default_rollout[algo])) * n_envs
    else:
        batch = n_envs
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


def make_model(args: Args, own: dict, kwargs: dict, env: VecEnv):
    """A new model, or with ``--resume`` the latest checkpoint's (its VecNormalize statistics
    and replay buffer too); returns ``(model, env, steps resumed from or None)``."""
    algo_cls = algorithm(args.algo)
    ckpt_dir = Path(args.out) / "checkpoints"
    resumed_from = latest_checkpoint(ckpt_dir) if args.resume else None
    if resumed_from is None:
        model = algo_cls(
            own.get("policy", "MlpPolicy"),
            env,
            seed=args.seed,
            device="cpu",
            verbose=args.verbose,
            tensorboard_log=str(Path(args.out) / "tb") if args.tensorboard else None,
            **kwargs,
        )
        if args.init_from is not None:
            init_from_agent(model, env, args.init_from)
        return model, env, None
    steps, path = resumed_from
    vecnorm = ckpt_dir / f"model_vecnormalize_{steps}_steps.pkl"
    if isinstance(env, VecNormalize) and vecnorm.exists():
        env = VecNormalize.load(str(vecnorm), env.venv)
    model = algo_cls.load(str(path), env=env, device="cpu")
    buffer = ckpt_dir / f"model_replay_buffer_{steps}_steps.pkl"
    if hasattr(model, "replay_buffer") and buffer.exists():
        model.load_replay_buffer(str(buffer))
    model.set_random_seed(args.seed + steps)
    return model, env, steps


def quiet_logger(model, args: Args) -> None:
    """Without TensorBoard, log to stdout only (at ``verbose >= 1``): SB3's default logger
    would make an empty folder in the temp dir at every ``learn()``."""
    if args.tensorboard:
        return
    outputs = [HumanOutputFormat(sys.stdout)] if args.verbose >= 1 else []
    model.set_logger(Logger(folder=None, output_formats=outputs))


def make_callbacks(
    args: Args, eval_env: VecEnv, n_envs: int, resumed: bool, after_eval=None
) -> list[BaseCallback]:
    """Critic warm-up (fine-tuning), evaluation on fixed episodes, checkpoints."""
    out = Path(args.out)
    callbacks: list[BaseCallback] = []
    if args.critic_warmup > 0 and not resumed:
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
                save_path=str(out / "checkpoints"),
                name_prefix="model",
                save_replay_buffer=True,
                save_vecnormalize=True,
            )
        )
    return callbacks


def save_models(model, out: Path) -> None:
    """The final model, and the best one where no evaluation ran (the final model is then the
    best), each with its VecNormalize statistics."""
    names = ["final"] if (out / "best_model.zip").exists() else ["final", "best"]
    for name in names:
        model.save(str(out / f"{name}_model.zip"))
        if isinstance(model.get_env(), VecNormalize):
            model.get_env().save(str(out / f"{name}_vecnormalize.pkl"))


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
    n_envs = int(args.n_envs or own.get("n_envs", 1))
    requested = int(args.timesteps or float(own.get("n_timesteps", 1e5)))
    total = whole_batches(requested, n_envs, args.algo, kwargs)
    gamma = kwargs.get("gamma", 0.99)

    record_path = out / "run.json"
    record = json.loads(record_path.read_text()) if args.resume and record_path.exists() else {}
    env = build_env(args, own, n_envs, gamma, training=True)
    model, env, resumed_from = make_model(args, own, kwargs, env)
    quiet_logger(model, args)
    resumed = resumed_from is not None
    # Training tasks from env reset seeds disjoint from every evaluation's (the benchmark's
    # 0-9, the evaluation callback's 10_000 + seed): sub-env i resets with offset + seed + i.
    env.seed(TRAIN_SEED_OFFSET + args.seed + (resumed_from or 0))
    done_steps = model.num_timesteps
    eval_env = build_env(args, own, 3, gamma, training=False)
    callbacks = [
        *(callbacks or []),
        *make_callbacks(args, eval_env, n_envs, resumed, after_eval),
    ]
    remaining = max(0, total - done_steps)
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=not resumed,
            progress_bar=args.progress,
            tb_log_name=args.algo,
        )
    save_models(model, out)

    sessions = record.get("sessions", [])
    sessions.append(
        {
            "from_steps": done_steps,
            "to_steps": model.num_timesteps,
            "wall_time_s": round(time.time() - start, 1),
            "resumed": resumed,
        }
    )
    record = {
        "args": dataclasses.asdict(args),
        "command": record.get("command", command or command_line(args)),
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
        from .shipped import export_run

        export_run(out, args.export)
    return record


def command_line(args: Args) -> str:
    """The ``python -m agents.train`` command that gives ``args``."""
    return cli.command_line(args, "python -m agents.train")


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
