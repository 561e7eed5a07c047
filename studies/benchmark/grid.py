"""Running the benchmark's grid: every policy on every (env, period, task, condition)."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
from gymnasium.envs.registration import registry

import sphere_env  # noqa: F401  (registers the ids)
from agents import available

from ..common.episodes import episode_metrics, run_episodes
from ..common.parallel import run_map
from ..common.policies import AGENT_NAME, make_policy
from . import seeds
from .config import CONDITIONS, Config, check_config


def grid_cells(cfg: Config) -> list[tuple]:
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


def run_group(cfg: Config, cell: tuple, name: str) -> tuple[list[dict], dict | None]:
    """One policy on one cell, an episode per seed: its rows, and its first episode where the
    cell is the nominal paper circle (for the plots)."""
    env_id, dt, task, cond = cell
    policy = make_policy(name, env_id, dt, pretrained_dir=cfg.pretrained_dir, custom=cfg.custom)
    if policy is None:
        return [], None
    records = run_episodes(env_id, dt, task, cfg.seeds, policy, CONDITIONS[cond])
    rows = []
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
    trace = records[0] if cond == "nominal" and task == "paper_circle" else None
    return rows, trace


def run(
    cfg: Config, progress: bool = True, jobs: int | None = 1, scheduler: str | None = None
) -> tuple[list[dict], list[dict], dict]:
    """Run the benchmark; returns ``(rows, summary, traces)`` (traces feed the plots).

    ``jobs`` worker processes (None: every core) or the Dask cluster at ``scheduler`` run the
    groups (:func:`studies.common.parallel.run_map`); the results do not depend on either.
    """
    check_config(cfg)
    work = [(cfg, cell, name) for cell in grid_cells(cfg) for name in cfg.policies]
    results = run_map(run_group, work, jobs, scheduler, progress, "benchmark")
    rows: list[dict] = []
    traces: dict = {}
    for (_, (env_id, dt, _task, _cond), name), (group_rows, trace) in zip(
        work, results, strict=True
    ):
        rows += group_rows
        if trace is not None:
            traces[(env_id, dt, name)] = trace
    return rows, summarize(rows), traces


def run_seed_study(cfg: Config, jobs: int | None = 1, scheduler: str | None = None):
    """The training-seed study (:mod:`studies.benchmark.seeds`) of the learned policies in
    ``cfg``."""
    if not cfg.seed_episodes:
        return [], []
    combos = [
        (algo, env_id, dt)
        for algo, env_id, dt in available(cfg.pretrained_dir)
        if AGENT_NAME.get(algo) in cfg.policies
        and env_id in cfg.envs
        and any(math.isclose(dt, c, rel_tol=1e-9) for c in cfg.control_dts)
    ]
    rows, found = seeds.run(
        combos, cfg.tasks, cfg.seed_episodes, cfg.pretrained_dir, jobs=jobs, scheduler=scheduler
    )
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
