"""Every policy's RMS as a multiple of the optimal open-loop tracking (:mod:`studies.limit`)."""

from __future__ import annotations

import math

import numpy as np

from ..common import reports
from ..limit import references
from .config import Config


def optimal_rows(cfg: Config, summary: list[dict], reference_rows=None) -> list[dict]:
    """Per (env, period, task) with references for all its seeds: the optimal RMS (mean over
    the seeds) and each policy's mean RMS as a multiple of it (nominal plant)."""
    refs = references.load(cfg.optimal_file) if reference_rows is None else reference_rows
    out = []
    cells = sorted(
        {(s["env"], s["control_dt"], s["task"]) for s in summary if s["condition"] == "nominal"}
    )
    for env_id, dt, task in cells:
        if task not in references.TASKS:
            continue
        task_seeds = (0,) if task == "paper_circle" else cfg.seeds
        found = [references.lookup(refs, env_id, dt, task, seed) for seed in task_seeds]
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


def ratio_cells(row: dict, policies) -> list[str]:
    return [f"{row[p]:.2f}x" if p in row and math.isfinite(row[p]) else "-" for p in policies]


def optimal_markdown(rows: list[dict], policies) -> str:
    header = ["env", "control_dt (s)", "task", "optimal (mm)", *policies]
    body = (
        [r["env"], f"{r['control_dt']:g}", r["task"], f"{1000 * r['optimal_rms']:.2f}"]
        + ratio_cells(r, policies)
        for r in rows
    )
    return reports.markdown_grid(header, body)
