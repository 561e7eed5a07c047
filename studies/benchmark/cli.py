"""Benchmark every policy on every task, model and control period: ``python -m studies.benchmark``.

The command line of :mod:`studies.benchmark`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any

from sphere_env.cli import HelpFormatter

from ..common.parallel import add_arguments, check_jobs
from . import verdict
from .config import BENCHMARK_POLICIES, ENVS, QUICK, TASKS, Config, check_config
from .grid import run, run_seed_study
from .limits import optimal_rows
from .output import write_outputs
from .tables import print_optimal, print_tables


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m studies.benchmark",
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("--out", default="runs/benchmark", help="output directory")
    parser.add_argument("--quick", action="store_true", help="a tiny grid (smoke test)")
    parser.add_argument("--envs", nargs="+", help=f"subset of {ENVS}")
    parser.add_argument("--control-dts", nargs="+", type=float, help="control periods, s")
    parser.add_argument("--tasks", nargs="+", help=f"subset of {TASKS}")
    parser.add_argument("--policies", nargs="+", help=f"subset of {BENCHMARK_POLICIES}")
    parser.add_argument("--seeds", nargs="+", type=int, help="evaluation seeds (all: 0 1 2)")
    parser.add_argument("--no-robustness", action="store_true", help="nominal plant only")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--pretrained-dir", help="directory of agents (the shipped ones)")
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="[NAME=]MODULE:FUNCTION",
        help="benchmark your own policy too: FUNCTION(env_id, control_dt) returns it; the row is "
        "NAME, or MODULE:FUNCTION without one (repeatable)",
    )
    add_arguments(parser)
    parser.add_argument(
        "--seed-episodes",
        type=int,
        help="episodes per task of the training-seed study and the verdict (0: neither)",
    )
    parser.add_argument("--no-verdict", action="store_true", help="leave out the verdict")
    ns = parser.parse_args(argv)
    cfg = QUICK if ns.quick else Config()
    changes: dict[str, Any] = {}
    for name in ("envs", "control_dts", "tasks", "policies", "seeds"):
        if getattr(ns, name):
            changes[name] = tuple(getattr(ns, name))
    # The robustness grid follows the nominal one where the user narrowed it.
    if ns.envs:
        changes["robust_envs"] = tuple(e for e in ns.envs if e in cfg.robust_envs)
    if ns.control_dts:
        changes["robust_dts"] = tuple(ns.control_dts)
    if ns.tasks:
        changes["robust_tasks"] = tuple(ns.tasks)
    if ns.no_robustness:
        changes["conditions"] = ()
    if ns.no_plots:
        changes["plots"] = False
    if ns.pretrained_dir:
        changes["pretrained_dir"] = ns.pretrained_dir
    if ns.seed_episodes is not None:
        changes["seed_episodes"] = ns.seed_episodes
    if ns.no_verdict:
        changes["verdict"] = False
    custom = []
    for item in ns.policy:
        name, sep, spec = item.partition("=")
        if not sep:  # MODULE:FUNCTION names its own row
            name, spec = item, item
        if not (name and ":" in spec):
            parser.error(f"--policy must be [NAME=]MODULE:FUNCTION, got {item!r}")
        custom.append((name, spec))
    if custom:
        if os.getcwd() not in sys.path:  # the console script does not add it, python -m does
            sys.path.insert(0, os.getcwd())
        changes["custom"] = tuple(custom)
        changes["policies"] = (*changes.get("policies", cfg.policies), *(n for n, _ in custom))
    cfg = dataclasses.replace(cfg, **changes)
    try:
        check_config(cfg)
        check_jobs(ns.jobs)
    except ValueError as exc:
        parser.error(str(exc))
    start = time.time()
    parallel = {"jobs": ns.jobs, "scheduler": ns.scheduler}
    try:
        rows, summary, traces = run(cfg, progress=not ns.no_progress, **parallel)
    except OSError as exc:  # no scheduler at that address
        parser.error(f"scheduler {ns.scheduler!r} cannot be reached: {exc}")
    if not rows:
        parser.error(
            f"policies {list(cfg.policies)} have no version for envs {list(cfg.envs)} at control "
            f"periods {list(cfg.control_dts)} s (e.g. the shipped agents exist at 0.1 and 0.15 s)"
        )
    seed_study = run_seed_study(cfg, **parallel)
    verdict_rows = verdict.run(cfg, **parallel) if cfg.verdict and cfg.seed_episodes else []
    verdict_summary = verdict.summarize(verdict_rows, **parallel) if verdict_rows else None
    wall = time.time() - start
    print_tables(summary, cfg.policies)
    limits = optimal_rows(cfg, summary)
    print_optimal(limits, cfg.policies)
    write_outputs(
        Path(ns.out), cfg, rows, summary, traces, seed_study, limits, verdict_rows, verdict_summary
    )
    print(f"{len(rows)} episodes in {wall:.0f} s; results in {ns.out}/")
    return 0
