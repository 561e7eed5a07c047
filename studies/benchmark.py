"""Benchmark every policy on every task, model and control period: ``python -m studies.benchmark``.

Policies: those of :mod:`studies.policies` (classical controllers and the shipped agents).
Both tuned controllers were tuned on the paper circle itself; the RL agents were not (they
train on random tasks). RL agents exist only at 0.1 and 0.15 s.

Tasks: ``step``, ``line``, ``circle`` (random instances of the env's tasks, one per seed, the same
for every policy) and ``paper_circle`` (:data:`sphere_env.trajectories.PAPER_CIRCLE`, from rest at
its start point). Robustness conditions (the plant differs, the controllers do not):
``mass+20%`` and ``mass-20%`` (shell and pendulum masses), ``disturbance`` (a constant 0.1 N m on
both motor axes), ``obs_noise`` (Gaussian, std 0.005 in observation units: 5 mm, 5 mm/s, ...),
``randomized`` (both masses drawn per episode within +-20 %, ``randomize=``).

Metrics (``baselines.metrics``): RMS and maximum tracking error over the episode (sampled at the
control instants, t = 0 included), control effort and peak torque, and for ``step`` the rise time,
overshoot and 2 % settling time of the distance covered towards the target. Everything goes into
``--out`` (default ``runs/benchmark``; the figures in the docs are ``--out docs/benchmark``):
``results.csv`` (one row per episode), ``summary.csv``
(mean and worst over seeds), ``results.json`` (configuration, rows, summary), the plots
``paths.png``, ``step_responses.png``, ``errors.png``, and, where agents of several training
seeds exist, the training-seed study (:mod:`studies.seeds`) in ``seeds.md`` and ``seeds.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.envs.registration import registry

import sphere_env  # noqa: F401  (registers the ids)
from agents import available
from sphere_env.cli import HelpFormatter
from sphere_env.config import EnvConfig, substeps

from . import optimal, reports, seeds
from .episodes import episode_metrics, run_episodes
from .policies import (
    CLASSICAL,
    CT_TUNED,
    LEARNED,
    LQR_TUNED,
    POLICIES,
    load_factory,
    make_policy,
)

ENVS = ("SphereRoll-v0", "SphereRoll-v1", "SphereRoll3D-v0", "SphereRoll3D-v1")
TASKS = ("step", "line", "circle", "paper_circle")
CONDITIONS = {
    "nominal": {},
    "mass+20%": {"params": {"sphere_mass": 3.6, "pendulum_mass": 2.4}},
    "mass-20%": {"params": {"sphere_mass": 2.4, "pendulum_mass": 1.6}},
    "disturbance": {"disturbance_torque": (0.1, 0.1)},
    "obs_noise": {"observation_noise": 0.005},
    # both masses drawn anew per episode within +-20 % (domain randomization)
    "randomized": {"randomize": {"sphere_mass": 0.2, "pendulum_mass": 0.2}},
}


@dataclass
class Config:
    """What to run. Defaults: the full benchmark (a few minutes on 2 cores)."""

    envs: tuple[str, ...] = ENVS
    control_dts: tuple[float, ...] = (0.001, 0.1, 0.15)
    tasks: tuple[str, ...] = TASKS
    policies: tuple[str, ...] = POLICIES
    seeds: tuple[int, ...] = (0, 1, 2)
    #: Robustness conditions, each run on these envs, control periods and tasks.
    conditions: tuple[str, ...] = (
        "mass+20%",
        "mass-20%",
        "disturbance",
        "obs_noise",
        "randomized",
    )
    robust_envs: tuple[str, ...] = ("SphereRoll-v0", "SphereRoll-v1")
    robust_dts: tuple[float, ...] = (0.1, 0.15)
    robust_tasks: tuple[str, ...] = ("step", "paper_circle")
    plots: bool = True
    pretrained_dir: str | None = None
    #: Episodes per random task in the training-seed study (:mod:`studies.seeds`); 0: none.
    seed_episodes: int = 10
    #: Optimal-tracking references (:mod:`studies.optimal`): an ``optimal.json`` path, or
    #: None for the shipped ones.
    optimal_file: str | None = None
    #: The user's own policies: ``(name, "module:function")``, the function called as
    #: ``function(env_id, control_dt)`` returning a policy with ``predict`` (or None).
    custom: tuple[tuple[str, str], ...] = ()


QUICK = Config(
    envs=("SphereRoll-v1",),
    control_dts=(0.1,),
    tasks=("step", "paper_circle"),
    seeds=(0,),
    conditions=("disturbance",),
    robust_envs=("SphereRoll-v1",),
    robust_dts=(0.1,),
    robust_tasks=("paper_circle",),
    seed_episodes=0,
)


def _check_choice(values, allowed, name):
    for value in values:
        if value not in allowed:
            raise ValueError(f"{name} must be drawn from {tuple(allowed)}, got {value!r}")


def check_config(cfg: Config) -> None:
    _check_choice(cfg.envs, ENVS, "envs")
    _check_choice(cfg.robust_envs, ENVS, "robust_envs")
    _check_choice(cfg.tasks, TASKS, "tasks")
    _check_choice(cfg.robust_tasks, TASKS, "robust_tasks")
    custom = dict(cfg.custom)
    for name, spec in custom.items():
        if name in POLICIES:
            raise ValueError(f"policy names must differ from the built-in {POLICIES}, got {name!r}")
        load_factory(spec)
    _check_choice(cfg.policies, (*POLICIES, *custom), "policies")
    _check_choice(cfg.conditions, tuple(CONDITIONS), "conditions")
    for dt in (*cfg.control_dts, *cfg.robust_dts):
        if not (isinstance(dt, (int, float)) and dt > 0 and math.isfinite(dt)):
            raise ValueError(f"control_dts must be times in (0, inf) s, got {dt!r}")
        substeps(dt, EnvConfig.physics_dt)  # a whole number of physics steps, or ValueError
    if not cfg.seeds:
        raise ValueError("seeds must hold at least one seed")
    for seed in cfg.seeds:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seeds must be integers >= 0, got {seed!r}")
    if not (isinstance(cfg.seed_episodes, int) and cfg.seed_episodes >= 0):
        raise ValueError(f"seed_episodes must be an integer >= 0, got {cfg.seed_episodes!r}")


# -- the benchmark ----------------------------------------------------------------------------
def jobs(cfg: Config) -> list[tuple]:
    """``(env_id, control_dt, task, condition)`` of every run group."""
    out = []
    for env_id in cfg.envs:
        if env_id not in registry:
            continue
        for dt in cfg.control_dts:
            for task in cfg.tasks:
                out.append((env_id, dt, task, "nominal"))
    for cond in cfg.conditions:
        for env_id in cfg.robust_envs:
            if env_id not in registry:
                continue
            for dt in cfg.robust_dts:
                for task in cfg.robust_tasks:
                    out.append((env_id, dt, task, cond))
    return out


def run(cfg: Config, progress: bool = True) -> tuple[list[dict], list[dict], dict]:
    """Run the benchmark; returns ``(rows, summary, traces)`` (traces feed the plots)."""
    check_config(cfg)
    from tqdm.auto import tqdm

    work = [(job, name) for job in jobs(cfg) for name in cfg.policies]
    rows: list[dict] = []
    traces: dict = {}
    for (env_id, dt, task, cond), name in tqdm(work, desc="benchmark", disable=not progress):
        policy = make_policy(name, env_id, dt, cfg.pretrained_dir, cfg.custom)
        if policy is None:
            continue
        records = run_episodes(env_id, dt, task, cfg.seeds, policy, CONDITIONS[cond])
        for seed, rec in zip(cfg.seeds, records, strict=True):
            row = {
                "env": env_id,
                "control_dt": dt,
                "task": task,
                "condition": cond,
                "policy": name,
                "seed": int(seed),
            }
            row.update(episode_metrics(rec, task))
            rows.append(row)
        if cond == "nominal" and task == "paper_circle":
            traces[(env_id, dt, name)] = records[0]
    return rows, summarize(rows), traces


def run_seed_study(cfg: Config) -> tuple[list[dict], list[dict]]:
    """The training-seed study (:mod:`studies.seeds`) of the learned policies in ``cfg``."""
    if not cfg.seed_episodes:
        return [], []
    combos = [
        (algo, env_id, dt)
        for algo, env_id, dt in available(cfg.pretrained_dir)
        if algo.upper() in cfg.policies
        and env_id in cfg.envs
        and any(math.isclose(dt, c, rel_tol=1e-9) for c in cfg.control_dts)
    ]
    rows, found = seeds.run(combos, cfg.tasks, cfg.seed_episodes, cfg.pretrained_dir)
    return rows, seeds.summarize(rows, found)


def summarize(rows: list[dict]) -> list[dict]:
    """Mean and worst RMS (and mean max error, failures) per condition and policy."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for row in rows:
        key = (row["env"], row["control_dt"], row["task"], row["condition"], row["policy"])
        groups[key].append(row)
    out = []
    for (env_id, dt, task, cond, name), group in groups.items():
        rms = np.array([r["rms_error"] for r in group])
        out.append(
            {
                "env": env_id,
                "control_dt": dt,
                "task": task,
                "condition": cond,
                "policy": name,
                "seeds": len(group),
                "rms_error_mean": float(rms.mean()),
                "rms_error_worst": float(rms.max()),
                "max_error_mean": float(np.mean([r["max_error"] for r in group])),
                "effort_mean": float(np.mean([r["effort"] for r in group])),
                "failed": int(sum(r["failed"] for r in group)),
                "mujoco_warnings": int(sum(r.get("mujoco_warnings", 0) for r in group)),
            }
        )
    return out


def optimal_rows(cfg: Config, summary: list[dict], reference_rows=None) -> list[dict]:
    """Per (env, period, task) with references for all its seeds: the optimal RMS (mean over
    the seeds) and each policy's mean RMS as a multiple of it (nominal plant)."""
    refs = optimal.load(cfg.optimal_file) if reference_rows is None else reference_rows
    out = []
    cells = sorted(
        {(s["env"], s["control_dt"], s["task"]) for s in summary if s["condition"] == "nominal"}
    )
    for env_id, dt, task in cells:
        if task not in optimal.TASKS:
            continue
        task_seeds = (0,) if task == "paper_circle" else cfg.seeds
        found = [optimal.lookup(refs, env_id, dt, task, seed) for seed in task_seeds]
        if not found or any(r is None for r in found):
            continue
        best = float(np.mean([r["rms_error"] for r in found]))
        entry = {"env": env_id, "control_dt": dt, "task": task, "optimal_rms": best}
        for s in summary:
            if s["condition"] == "nominal" and (s["env"], s["control_dt"], s["task"]) == (
                env_id,
                dt,
                task,
            ):
                entry[s["policy"]] = s["rms_error_mean"] / best
        out.append(entry)
    return out


def _ratio_cells(row: dict, policies) -> list[str]:
    return [f"{row[p]:.2f}x" if p in row and math.isfinite(row[p]) else "-" for p in policies]


def optimal_markdown(rows: list[dict], policies) -> str:
    lines = [
        "| env | control_dt (s) | task | optimal (mm) | " + " | ".join(policies) + " |",
        "|---|---|---|---|" + "---|" * len(policies),
    ]
    for r in rows:
        cells = _ratio_cells(r, policies)
        lines.append(
            f"| {r['env']} | {r['control_dt']:g} | {r['task']} | {1000 * r['optimal_rms']:.2f} | "
            + " | ".join(cells)
            + " |"
        )
    return "\n".join(lines)


def best_by_family(summary: list[dict], task: str = "paper_circle") -> list[dict]:
    """Per (env, control_dt): the best classical and the best learned policy on ``task``."""
    cells: dict[tuple, dict] = defaultdict(dict)
    for s in summary:
        if s["task"] == task and s["condition"] == "nominal":
            cells[(s["env"], s["control_dt"])][s["policy"]] = s["rms_error_mean"]
    out = []
    for (env_id, dt), by_policy in cells.items():
        classical = {p: v for p, v in by_policy.items() if p in CLASSICAL}
        learned = {p: v for p, v in by_policy.items() if p in LEARNED}
        entry = {"env": env_id, "control_dt": dt}
        for fam, d in (("classical", classical), ("learned", learned)):
            if d:
                best = min(d, key=d.get)
                entry[f"best_{fam}"] = best
                entry[f"best_{fam}_rms"] = d[best]
        out.append(entry)
    return out


# -- output -----------------------------------------------------------------------------------
def table_rows(summary: list[dict], policies, condition_filter=None):
    """Rows ``(env, dt, task, condition, cells...)`` of mean RMS in mm per policy."""
    cells: dict[tuple, dict] = defaultdict(dict)
    for s in summary:
        if condition_filter is not None and not condition_filter(s["condition"]):
            continue
        mark = "*" if s["failed"] else ""
        cells[(s["env"], s["control_dt"], s["task"], s["condition"])][s["policy"]] = (
            reports.fmt_mm(s["rms_error_mean"]) + mark
        )
    return [(*key, *(cells[key].get(p, "-") for p in policies)) for key in cells]


def short_env(env_id: str) -> str:
    return env_id.replace("SphereRoll", "").lstrip("-")


def print_tables(summary: list[dict], policies) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(120, Console().width))
    for title, filt in (
        ("nominal", lambda c: c == "nominal"),
        ("robustness", lambda c: c != "nominal"),
    ):
        rows = table_rows(summary, policies, filt)
        if not rows:
            continue
        table = Table(title=f"RMS tracking error, mm, mean over seeds ({title}; * = a run failed)")
        for col in ("env", "dt s", "task", "condition", *policies):
            table.add_column(col, justify="right" if col in policies else "left", no_wrap=True)
        for env_id, dt, *rest in rows:
            table.add_row(short_env(env_id), f"{dt:g}", *map(str, rest))
        console.print(table)


def print_optimal(rows: list[dict], policies) -> None:
    from rich.console import Console
    from rich.table import Table

    if not rows:
        return
    table = Table(title="RMS error as a multiple of the optimal open-loop tracking (nominal)")
    for col in ("env", "dt s", "task", "optimal mm", *policies):
        table.add_column(col, justify="left" if col in ("env", "task") else "right")
    for r in rows:
        cells = _ratio_cells(r, policies)
        table.add_row(
            short_env(r["env"]),
            f"{r['control_dt']:g}",
            r["task"],
            f"{1000 * r['optimal_rms']:.2f}",
            *cells,
        )
    Console(width=max(120, Console().width)).print(table)


def markdown_table(summary: list[dict], policies, task="paper_circle") -> str:
    """Markdown table of mean RMS (mm) on ``task``, nominal plant, one row per env and period."""
    lines = [
        "| env | control_dt (s) | " + " | ".join(policies) + " |",
        "|---|---|" + "---|" * len(policies),
    ]
    for row in table_rows(summary, policies, lambda c: c == "nominal"):
        if row[2] == task:
            lines.append(f"| {row[0]} | {row[1]:g} | " + " | ".join(row[4:]) + " |")
    return "\n".join(lines)


def write_outputs(
    out: Path, cfg: Config, rows, summary, traces, seed_study=((), ()), limits=None
) -> None:
    """Write the results; no wall-clock fields, so the same run gives the same files."""
    out.mkdir(parents=True, exist_ok=True)
    seed_rows, seed_summary = seed_study
    if seed_summary:
        reports.write_json(out / "seeds.json", {"summary": seed_summary, "rows": seed_rows})
        (out / "seeds.md").write_text(seeds.markdown(seed_summary, cfg.seed_episodes))
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in rows[0], k))
    reports.write_csv(out / "results.csv", rows, keys)
    reports.write_csv(out / "summary.csv", summary)
    agents_info = [
        {"algo": a, "env_id": e, "control_dt": dt} for a, e, dt in available(cfg.pretrained_dir)
    ]
    reports.write_json(
        out / "results.json",
        {
            "config": dataclasses.asdict(cfg),
            "conditions": CONDITIONS,
            "ct_tuned": CT_TUNED,
            "lqr_tuned": LQR_TUNED,
            "pretrained": agents_info,
            "best_on_paper_circle": best_by_family(summary),
            "summary": summary,
            "rows": rows,
        },
    )
    (out / "paper_circle_table.md").write_text(markdown_table(summary, cfg.policies) + "\n")
    if limits is None:
        limits = optimal_rows(cfg, summary)
    if limits:
        reports.write_json(out / "optimal.json", limits)
        (out / "optimal_table.md").write_text(optimal_markdown(limits, cfg.policies) + "\n")
    if cfg.plots:
        from .benchmark_plots import plot_all

        plot_all(out, cfg, summary, traces)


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
    parser.add_argument("--policies", nargs="+", help=f"subset of {POLICIES}")
    parser.add_argument("--seeds", nargs="+", type=int, help="evaluation seeds (all: 0 1 2)")
    parser.add_argument("--no-robustness", action="store_true", help="nominal plant only")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--pretrained-dir", help="directory of agents (the shipped ones)")
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME=MODULE:FUNCTION",
        help="benchmark your own policy too: FUNCTION(env_id, control_dt) returns it (repeatable)",
    )
    parser.add_argument(
        "--seed-episodes", type=int, help="episodes per task of the training-seed study (0: none)"
    )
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
    custom = []
    for item in ns.policy:
        name, sep, spec = item.partition("=")
        if not (sep and name):
            parser.error(f"--policy must be NAME=MODULE:FUNCTION, got {item!r}")
        custom.append((name, spec))
    if custom:
        if os.getcwd() not in sys.path:  # the console script does not add it, python -m does
            sys.path.insert(0, os.getcwd())
        changes["custom"] = tuple(custom)
        changes["policies"] = (*changes.get("policies", cfg.policies), *(n for n, _ in custom))
    cfg = dataclasses.replace(cfg, **changes)
    try:
        check_config(cfg)
    except ValueError as exc:
        parser.error(str(exc))
    start = time.time()
    rows, summary, traces = run(cfg, progress=not ns.no_progress)
    if not rows:
        parser.error(
            f"policies {list(cfg.policies)} have no version for envs {list(cfg.envs)} at control "
            f"periods {list(cfg.control_dts)} s (e.g. the shipped agents exist at 0.1 and 0.15 s)"
        )
    seed_study = run_seed_study(cfg)
    wall = time.time() - start
    print_tables(summary, cfg.policies)
    limits = optimal_rows(cfg, summary)
    print_optimal(limits, cfg.policies)
    write_outputs(Path(ns.out), cfg, rows, summary, traces, seed_study, limits)
    print(f"{len(rows)} episodes in {wall:.0f} s; results in {ns.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
