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
overrides), evaluates the deterministic policy every ``--eval-freq`` steps on fixed episodes,
reports the mean evaluation reward (in the env's own units, before the training-only reward
scale) to Optuna, and is pruned when it falls below the median of earlier trials at the same
step. The objective is the trial's best evaluation, the one ``--export`` would ship.

At the end the worker writes the study's best parameters as a hyperparameter file (the env's
full YAML entry with the best values applied) that ``agents.train --hyperparams-file`` reads.
``--trials 0`` only writes that file, e.g. once all workers are done.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.callbacks import BaseCallback

from sphere_env.checks import choice

from . import cli
from .algos import ALGOS
from .hyperparameters import apply_overrides, load_hyperparams
from .train import Args, check_args, hyperparams_of, train

__all__ = [
    "SEARCH_SPACES",
    "TuneArgs",
    "best_hyperparams",
    "creation_lock",
    "database_url",
    "make_storage",
    "main",
    "run",
]


def _ppo_space(trial) -> dict[str, Any]:
    lr = trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True)
    return {
        "learning_rate": f"lin_{lr:.3g}",
        "n_steps": trial.suggest_categorical("n_steps", [64, 128, 256]),
        "batch_size": trial.suggest_categorical("batch_size", [512, 1024, 2048, 4096]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "gamma_horizon": trial.suggest_categorical("gamma_horizon", [2.0, 4.0, 8.0]),
        "policy_kwargs.log_std_init": trial.suggest_float("log_std_init", -2.5, -0.5),
    }


def _sac_space(trial) -> dict[str, Any]:
    width = trial.suggest_categorical("net_width", [64, 128, 256])
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "n_steps": trial.suggest_categorical("n_steps", [1, 3, 5, 8]),
        "target_entropy": trial.suggest_float("target_entropy", -8.0, -1.0),
        "action_scale": trial.suggest_categorical("action_scale", [0.2, 0.4, 0.6, 1.0]),
        "reward_scale": trial.suggest_categorical("reward_scale", [1.0, 10.0, 30.0]),
        "gamma_horizon": trial.suggest_categorical("gamma_horizon", [2.0, 4.0, 8.0]),
        "policy_kwargs.net_arch": [width, width],
    }


#: The sampled hyperparameters of each algorithm, as ``agents.train`` override keys.
SEARCH_SPACES = {"ppo": _ppo_space, "sac": _sac_space}


@dataclass
class TuneArgs:
    """Command-line arguments of ``python -m agents.tune``."""

    algo: str = field(metadata={"help": f"one of {ALGOS}"})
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
    best_file: str | None = field(
        default=None, metadata={"help": "best-parameter YAML (OUT/STUDY/best_ALGO.yml)"}
    )


def check_storage(storage: str) -> str:
    """Return ``storage`` if it is a journal file path or a database URL whose driver imports.

    Parameters
    ----------
    storage : str
        A path ending in ``.log`` or an Optuna database URL.

    Returns
    -------
    str
        ``storage``, unchanged.

    Raises
    ------
    ValueError
        If ``storage`` is neither, names an unknown database, or its driver is not installed.
    """
    if storage.endswith(".log"):
        return storage
    if "://" not in storage:
        raise ValueError(
            "storage must be a database URL (sqlite:///f.db, postgresql://..., mysql://...) "
            f"or a journal file path ending in .log, got {storage!r}"
        )
    import sqlalchemy

    try:
        url = sqlalchemy.engine.make_url(database_url(storage))
        url.get_dialect().import_dbapi()
    except sqlalchemy.exc.ArgumentError as exc:  # the password is not in the message
        raise ValueError(f"storage must be a database URL: {exc}") from None
    except ImportError as exc:
        raise ValueError(
            f"storage {url.drivername}:// needs a database driver that is not installed "
            f"({exc}); pip install 'sphereroll[tune]' installs the one of postgresql://"
        ) from None
    return storage


def database_url(storage: str) -> str:
    """The SQLAlchemy URL of a database ``storage``: ``postgresql://`` with psycopg 3.

    Parameters
    ----------
    storage : str
        An Optuna database URL.

    Returns
    -------
    str
        ``storage`` with ``postgresql://`` read as ``postgresql+psycopg://``, the driver the
        ``tune`` extra installs; any other URL, with or without a driver, unchanged.
    """
    scheme, sep, rest = storage.partition("://")
    return f"postgresql+psycopg://{rest}" if sep and scheme == "postgresql" else storage


#: The PostgreSQL advisory lock held while a worker creates the tables or joins the study
#: (one 64-bit key per database: the bytes of ``b"sphrtune"``).
CREATION_LOCK = int.from_bytes(b"sphrtune", "big")


@contextmanager
def creation_lock(storage: str) -> Iterator[None]:
    """Hold the PostgreSQL advisory lock ``CREATION_LOCK`` of ``storage``'s database.

    Workers started together against a fresh database would otherwise all create Optuna's
    tables at once, and all but one fail (``IntegrityError`` on ``pg_type_typname_nsp_index``).
    The lock is the session's, on a connection of its own that the block closes: the server
    releases it then, or when the worker dies and its connection drops.

    Parameters
    ----------
    storage : str
        A journal file path or an Optuna database URL; only PostgreSQL is locked, every other
        storage gets a block without a lock.

    Yields
    ------
    None
        While the lock is held.
    """
    if storage.endswith(".log"):
        yield
        return
    import sqlalchemy

    url = sqlalchemy.engine.make_url(database_url(storage))
    if url.get_backend_name() != "postgresql":
        yield
        return
    # Without a pool, closing the connection ends the session, which releases the lock.
    engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
    try:
        with engine.connect() as connection:
            connection.execute(sqlalchemy.text(f"SELECT pg_advisory_lock({CREATION_LOCK})"))
            yield
    finally:
        engine.dispose()


def make_storage(storage: str):
    """An Optuna storage: a journal file for a path ending in ``.log``, else a database.

    Parameters
    ----------
    storage : str
        A path ending in ``.log`` (its folder is created) or an Optuna database URL
        (``postgresql://`` is read as ``postgresql+psycopg://``, see `database_url`).

    Returns
    -------
    optuna.storages.BaseStorage
        A ``JournalStorage`` or an ``RDBStorage``, whose tables exist: on PostgreSQL they are
        created under `creation_lock`, so any number of workers may call this at once.
    """
    import optuna
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    if check_storage(storage).endswith(".log"):
        path = Path(storage)
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path)))
    with creation_lock(storage):
        return optuna.storages.RDBStorage(database_url(storage))


def _to_yaml_value(value: Any) -> str:
    return json.dumps(value) if isinstance(value, list) else str(value)


def _sampled_overrides(algo: str, trial) -> list[str]:
    """The ``key=value`` overrides of the values ``trial`` samples from the search space."""
    return [f"{k}={_to_yaml_value(v)}" for k, v in SEARCH_SPACES[algo](trial).items()]


def overrides_of(params: dict[str, Any], algo: str) -> list[str]:
    """The ``key=value`` overrides of a trial's parameters (replays its search space)."""
    import optuna

    return _sampled_overrides(algo, optuna.trial.FixedTrial(params))


class ReportEvaluation(BaseCallback):
    """After each evaluation: report the mean reward (env units) and stop if pruned."""

    def __init__(self, trial, reward_scale: float):
        super().__init__()
        self.trial = trial
        self.reward_scale = reward_scale
        self.best = -math.inf
        self.pruned = False

    def _on_step(self) -> bool:
        value = float(self.parent.last_mean_reward) / self.reward_scale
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
    choice(args.algo, "algo", ALGOS)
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


def objective(args: TuneArgs, trial) -> float:
    import optuna

    out = Path(args.out) / args.study_name / f"trial_{trial.number:04d}"
    train_args = _train_args(args, _sampled_overrides(args.algo, trial), out)
    _, own, _ = hyperparams_of(train_args)
    report = ReportEvaluation(trial, float(own.get("reward_scale", 1.0)))
    record = train(train_args, after_eval=report)
    trial.set_user_attr("run_dir", str(out))
    trial.set_user_attr("timesteps", record["timesteps"])
    trial.set_user_attr("wall_time_s", record["wall_time_s"])
    if report.pruned:
        raise optuna.TrialPruned()
    return report.best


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
        header = (
            f"# Best of Optuna study {args.study_name!r}: trial {best.number}, mean evaluation "
            f"reward {best.value:.4g} after {args.timesteps} steps\n"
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
