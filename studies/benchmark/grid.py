"""Running the benchmark's grid: every policy on every (env, period, task, condition)."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
from gymnasium.envs.registration import registry

import sphere_env  # noqa: F401  (registers the ids)
from agents import available

from ..common.episodes import episode_metrics, run_episodes
from ..common.policies import make_policy
from . import seeds
from .config import CONDITIONS, Config, check_config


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
        policy = make_policy(name, env_id, dt, pretrained_dir=cfg.pretrained_dir, custom=cfg.custom)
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
