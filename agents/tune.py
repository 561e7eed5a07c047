"""Tune PPO or SAC hyperparameters with Optuna; any number of workers share one study.

Usage::

    python -m agents.tune --algo sac --env SphereRoll-v1 --control-dt 0.1 --trials 20 \\
        --timesteps 200000 --storage runs/tune/sac.log --study-name sac_v1_0.1

Every worker process (on one machine or several) that names the same ``--storage`` and
``--study-name`` joins the same study and runs its own ``--trials`` trials. ``--storage`` is an
Optuna database URL (``postgresql://...`` or ``mysql+pymysql://...`` for a cluster,
``sqlite:///tune.db`` for one machine) or a path ending in ``.log``: a journal file, which
any number of processes can share on one disk or on a network file system.

PostgreSQL goes through psycopg 3, the driver the ``tune`` extra installs: ``postgresql://`` is
read as ``postgresql+psycopg://`` (the default driver of ``postgresql://`` is psycopg2 in
SQLAlchemy 2.0 and psycopg 3 from 2.1 on, so the plain URL works with either); a URL naming
another driver, e.g. ``postgresql+psycopg2://``, is used as it is and needs that driver. Any
number of workers may start at the same moment against a fresh PostgreSQL database: each
creates Optuna's tables and joins (or creates) the study while it holds a PostgreSQL advisory
lock, so the tables and the study are created once, by the first, and the others find them.

Each trial trains with ``agents.train`` (the YAML entry of ``--env`` with the sampled values as
overrides). The search space holds the training reward (``squared_error_weight``) and the
domain-randomization range (``randomize``) besides the algorithm's settings. After every
evaluation of ``agents.train`` (every ``--eval-freq`` steps) the trial scores the deterministic
policy by :func:`tracking_score`: minus the mean penalized RMS tracking error (m) on the
training tasks of :mod:`sphere_env.protocol` (random step, line and circle tasks at env reset seeds
100-109, disjoint from the benchmark's evaluation seeds, on the nominal plant and on randomized
ones), the objective the classical controllers are tuned with too, independent of the sampled
training reward. The score is reported to Optuna; a trial is pruned when it falls below the
median of earlier trials at the same step. The objective is the trial's best score. (The
trained run itself, and ``--export``, keep the policy of the best mean evaluation reward.)

With ``--enqueue-defaults`` the first trial of a new study takes the env's YAML entry's own
values (:func:`agents.search_space.entry_params`), so the study says whether it beats the
settings it started from. The search spaces are in :mod:`agents.search_space`.

A worker stopped in the middle of a trial leaves that trial running in the storage for good.
``--retry-interrupted``, given to the next worker while no other one runs, marks such trials
failed and queues their parameters again, so the next trials rerun them from the start.

At the end the worker writes the study's best parameters as a hyperparameter file (the env's
full YAML entry with the best values applied) that ``agents.train --hyperparams-file`` reads.
``--trials 0`` only writes that file, e.g. once all workers are done.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.callbacks import BaseCallback

from sphere_env.checks import choice

from . import cli
from .hyperparameters import action_metadata, apply_overrides, load_hyperparams
from .search_space import SEARCH_SPACES, entry_params, overrides_of, sampled_overrides
from .storage import check_storage, creation_lock, make_storage
from .train import Args, check_args, hyperparams_of, train

__all__ = [
    "SEARCH_SPACES",
    "TuneArgs",
    "best_hyperparams",
    "entry_params",
    "make_storage",
    "main",
    "run",
    "tracking_score",
]


@dataclass
class TuneArgs:
    """Command-line arguments of ``python -m agents.tune``."""

    algo: str = field(metadata={"help": f"one of {tuple(SEARCH_SPACES)}"})
    env: str = field(
        default="SphereRoll-v1", metadata={"help": "env id (an entry of the algorithm's YAML file)"}
    )
    control_dt: float = field(default=0.1, metadata={"help": "control period, s"})
    task: str = field(default="mixed", metadata={"help": "training task"})
    trials: int = field(default=10, metadata={"help": "trials this worker runs (0: export only)"})
    timesteps: int = field(default=200_000, metadata={"help": "env steps per trial"})
    storage: str = field(
        default="runs/tune/study.log",
        metadata={"help": "database URL, or a journal file path ending .log"},
    )
    study_name: str = field(default="sphereroll", metadata={"help": "study shared by all workers"})
    out: str = field(
        default="runs/tune", metadata={"help": "run folders go to OUT/STUDY_NAME/trial_NNNN"}
    )
    eval_freq: int | None = field(
        default=None, metadata={"help": "steps between evaluations (timesteps/5)"}
    )
    eval_episodes: int = field(default=12, metadata={"help": "episodes per evaluation"})
    n_envs: int | None = field(default=None, metadata={"help": "override n_envs of the YAML"})
    seed: int = field(default=0, metadata={"help": "training seed of every trial"})
    sampler_seed: int | None = field(default=None, metadata={"help": "TPE sampler seed (random)"})
    startup_trials: int = field(default=5, metadata={"help": "random trials first"})
    hyperparams: list[str] = field(default_factory=list, metadata={"help": "fixed overrides"})
    enqueue_defaults: bool = field(
        default=False,
        metadata={"help": "a new study's first trial takes the YAML entry's own values"},
    )
    retry_interrupted: bool = field(
        default=False,
        metadata={
            "help": "fail the study's running trials and queue their values again (only when "
            "no other worker runs)"
        },
    )
    best_file: str | None = field(
        default=None, metadata={"help": "best-parameter YAML (OUT/STUDY/best_ALGO.yml)"}
    )


def tracking_score(
    model,
    env_id: str,
    control_dt: float,
    action_scale: float = 1.0,
    action_curve: str = "linear",
    **kwargs,
):
    """Minus the mean penalized RMS tracking error (m) of ``model``'s deterministic policy.

    Parameters
    ----------
    model : stable_baselines3 PPO or SAC
        With its VecNormalize env (if any), whose observation statistics the policy uses.
    env_id : str
        The env the episodes run on.
    control_dt : float
        Control period (s).
    action_scale : float
        agents.train's ``action_scale`` of the run (the policy's actions are multiplied by it).
    action_curve : str
        agents.train's ``action_curve`` of the run, ``"linear"`` or ``"cubic"``.
    **kwargs
        Passed to :func:`sphere_env.protocol.training_score` (``seeds``, ``tasks``, ``plants``);
        default: the training tasks, nominal and randomized plants.

    Returns
    -------
    float
        ``-mean(penalized RMS)``: 0 is perfect tracking, a failed episode counts 1-2 m
        (``sphere_env.protocol.penalized_rms``).
    """
    from sphere_env.protocol import training_score

    from .shipped import policy_from_sb3

    extra = action_metadata({"action_scale": action_scale, "action_curve": action_curve})
    policy = policy_from_sb3(
        model, model.get_vec_normalize_env(), env_id=env_id, control_dt=control_dt, **extra
    )
    value, _ = training_score(policy, env_id, control_dt, **kwargs)
    return -value


class ReportEvaluation(BaseCallback):
    """After each evaluation: report the policy's :func:`tracking_score` and stop if pruned."""

    def __init__(self, trial, env_id: str, control_dt: float, **action):
        super().__init__()
        self.trial = trial
        self.env_id = env_id
        self.control_dt = control_dt
        self.action = action  # action_scale, action_curve: as tracking_score takes them
        self.best = -math.inf
        self.pruned = False
        self.history: list[dict[str, float]] = []

    def _on_step(self) -> bool:
        value = tracking_score(self.model, self.env_id, self.control_dt, **self.action)
        self.history.append(
            {
                "timesteps": int(self.num_timesteps),
                "score": value,
                "mean_reward": float(self.parent.last_mean_reward),
            }
        )
        if not math.isfinite(value):
            self.pruned = True
            return False
        self.best = max(self.best, value)
        self.trial.report(value, self.num_timesteps)
        if self.trial.should_prune():
            self.pruned = True
            return False
        return True


def check_tune_args(args: TuneArgs) -> None:
    """Raise ``ValueError`` naming the first bad argument (before any study or run exists)."""
    choice(args.algo, "algo", tuple(SEARCH_SPACES))
    if args.trials < 0:
        raise ValueError(f"trials must be an integer >= 0, got {args.trials!r}")
    if args.eval_freq is not None and not 0 < args.eval_freq <= args.timesteps:
        raise ValueError(f"eval_freq must be in [1, timesteps], got {args.eval_freq!r}")
    if args.startup_trials < 0:
        raise ValueError(f"startup_trials must be >= 0, got {args.startup_trials!r}")
    check_storage(args.storage)
    if args.n_envs is not None and args.n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {args.n_envs!r}")
    check_args(_train_args(args, [], Path(args.out)))  # env, period, fixed hyperparameters
    if args.enqueue_defaults:  # the entry must lie inside the search space
        default_params(args)


def _train_args(args: TuneArgs, overrides: list[str], out: Path) -> Args:
    return Args(
        algo=args.algo,
        env=args.env,
        task=args.task,
        control_dt=args.control_dt,
        timesteps=args.timesteps,
        seed=args.seed,
        out=str(out),
        hyperparams=[*overrides, *fixed_overrides(args)],  # the user's fixed values win
        eval_freq=args.eval_freq or max(1, args.timesteps // 5),
        eval_episodes=args.eval_episodes,
        checkpoint_freq=0,
        progress=False,
    )


def fixed_overrides(args: TuneArgs) -> list[str]:
    """The user's fixed values (``--hyperparams``, ``--n-envs``), kept in the best file too."""
    n_envs = [f"n_envs={args.n_envs}"] if args.n_envs is not None else []
    return [*args.hyperparams, *n_envs]


def default_params(args: TuneArgs) -> dict[str, Any]:
    """The search-space parameters of the env's YAML entry with the user's fixed values, the
    first trial of ``--enqueue-defaults``."""
    entry = apply_overrides(load_hyperparams(args.algo, args.env), fixed_overrides(args))
    return entry_params(args.algo, entry)


def objective(args: TuneArgs, trial) -> float:
    import optuna

    out = Path(args.out) / args.study_name / f"trial_{trial.number:04d}"
    train_args = _train_args(args, sampled_overrides(args.algo, trial), out)
    _, own, _ = hyperparams_of(train_args)
    report = ReportEvaluation(trial, args.env, args.control_dt, **action_metadata(own))
    record = train(train_args, after_eval=report)
    trial.set_user_attr("evaluations", report.history)
    trial.set_user_attr("run_dir", str(out))
    trial.set_user_attr("timesteps", record["timesteps"])
    trial.set_user_attr("wall_time_s", record["wall_time_s"])
    if report.pruned:
        raise optuna.TrialPruned()
    return report.best


def retry_interrupted(study, storage) -> list[int]:
    """Mark ``study``'s running trials failed and queue each one's parameters again; returns
    the failed trials' numbers. A worker stopped mid-trial leaves its trial running in the
    storage for good (a journal file has no heartbeat), so this is only right while no other
    worker runs on the study."""
    import optuna

    running = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))
    for trial in running:
        storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.FAIL)
        study.enqueue_trial(trial.params, user_attrs={"retry_of": trial.number})
    return [trial.number for trial in running]


def best_hyperparams(study, algo: str, env_id: str, fixed: list[str] = ()) -> dict[str, Any]:
    """The env's full YAML entry with the study's best parameters (and ``fixed``) applied."""
    overrides = [*overrides_of(study.best_trial.params, algo), *fixed]
    return apply_overrides(load_hyperparams(algo, env_id), overrides)


def run(args: TuneArgs) -> dict[str, Any]:
    """Join (or create) the study, run ``args.trials`` trials, write the best-parameter file."""
    import optuna

    check_tune_args(args)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = make_storage(args.storage)
    with creation_lock(args.storage):  # the first worker creates the study, the others join
        study = optuna.create_study(
            study_name=args.study_name,
            storage=storage,
            load_if_exists=True,
            direction="maximize",
            sampler=optuna.samplers.TPESampler(
                seed=args.sampler_seed, n_startup_trials=args.startup_trials
            ),
            pruner=optuna.pruners.MedianPruner(
                n_startup_trials=args.startup_trials, n_warmup_steps=0
            ),
        )
        if args.enqueue_defaults and not study.trials:
            study.enqueue_trial(default_params(args))
        if args.retry_interrupted:
            retry_interrupted(study, storage)
        study.set_user_attr("algo", args.algo)
        study.set_user_attr("env", args.env)
        study.set_user_attr("control_dt", args.control_dt)
    if args.trials:
        study.optimize(
            lambda trial: objective(args, trial),
            n_trials=args.trials,
            # A diverging trial (NaN in the networks) fails alone; the worker goes on.
            catch=(ValueError, RuntimeError, FloatingPointError),
        )
    summary: dict[str, Any] = {
        "study": args.study_name,
        "trials": len(study.trials),
        "complete": sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials),
        "pruned": sum(t.state == optuna.trial.TrialState.PRUNED for t in study.trials),
    }
    completed = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if completed:
        best = study.best_trial
        path = Path(args.best_file or Path(args.out) / args.study_name / f"best_{args.algo}.yml")
        path.parent.mkdir(parents=True, exist_ok=True)
        entry = best_hyperparams(study, args.algo, args.env, fixed_overrides(args))
        # the steps the trial ran, not this call's --timesteps (an export-only call may differ)
        steps = best.user_attrs.get("timesteps", args.timesteps)
        header = (
            f"# Best of Optuna study {args.study_name!r}: trial {best.number}, tracking score "
            f"{best.value:.4g} (minus the mean penalized RMS error, m, on the training tasks) "
            f"after {steps} steps\n"
            f"# python -m agents.train --algo {args.algo} --env {args.env} "
            f"--control-dt {args.control_dt} --hyperparams-file {path}\n"
        )
        path.write_text(header + yaml.safe_dump({args.env: entry}, sort_keys=False))
        summary.update(best_trial=best.number, best_value=best.value, best_file=str(path))
    return summary


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m agents.tune``: one ``--flag`` per field of :class:`TuneArgs`."""
    return cli.build_parser(TuneArgs, "python -m agents.tune", __doc__.split("\n\n")[0])


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = TuneArgs(**vars(parser.parse_args(argv)))
    try:
        check_tune_args(args)
    except ValueError as exc:
        parser.error(str(exc))
    print(json.dumps(run(args)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
