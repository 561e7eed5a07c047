"""The limit of every benchmark episode: optimal open-loop tracking (``optimal_tracking``).

    python -m studies.limit                              # into runs/limit/
    python -m studies.limit --out studies/limit/data     # refresh what the benchmark reads

For the paper circle and the random steps of the benchmark (evaluation seeds 0, 1, 2) on
SphereRoll-v0 and -v1 at 0.1 and 0.15 s, the best torque sequence under the 2.5 N m bound on the
env's own model, from the env's own start state: a lower bound on the RMS error of any policy on
the same episode. Each takes 10-60 s of IPOPT, so the benchmark reads the shipped results
(``studies/limit/data/optimal.json``) instead of solving again; the 1 ms period is left out
(20,000 shooting intervals per axis, several minutes per episode).

Writes ``optimal.json`` (per episode: RMS, maximum error, the warm-start policy and every tried
policy's RMS, IPOPT's status; for the paper circle also the positions and torques, for the
benchmark's plot) and ``optimal.md``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401
from baselines.trajopt import optimal_tracking
from sphere_env.cli import HelpFormatter

from ..common import reports
from ..common.episodes import task_argument
from ..common.parallel import add_arguments, check_jobs, run_map

__all__ = ["DATA_FILE", "ENVS", "CONTROL_DTS", "TASKS", "SEEDS", "compute", "load", "lookup"]

DATA_FILE = Path(__file__).with_name("data") / "optimal.json"
ENVS = ("SphereRoll-v0", "SphereRoll-v1")
CONTROL_DTS = (0.1, 0.15)
TASKS = ("paper_circle", "step")
SEEDS = (0, 1, 2)


def episodes(envs=ENVS, control_dts=CONTROL_DTS, tasks=TASKS, seeds=SEEDS) -> list[tuple]:
    """``(env_id, control_dt, task, seed)`` of every reference (the paper circle: seed 0)."""
    return [
        (env_id, dt, task, seed)
        for env_id in envs
        for dt in control_dts
        for task in tasks
        for seed in ((0,) if task == "paper_circle" else seeds)
    ]


def solve(env_id: str, dt: float, task: str, seed: int, progress: bool = True) -> dict:
    """The optimal tracking of one episode, as a row without wall-clock fields."""
    start = time.perf_counter()
    env = gym.make(env_id, task=task_argument(task), control_dt=dt)
    episode_time = env.unwrapped.episode_time
    env.close()
    res = optimal_tracking(env_id, task_argument(task), dt, episode_time, seed=seed)
    row = {
        "env": env_id,
        "control_dt": dt,
        "task": task,
        "seed": seed,
        "episode_time": episode_time,
        "rms_error": res["rms"],
        "max_error": res["max_error"],
        "warm_start": res["warm_start"],
        "policy_rms": res["policy_rms"],
        "status": res["status"],
    }
    if task == "paper_circle":
        row["position"] = res["position"].round(9).tolist()
        row["reference"] = res["reference"].round(9).tolist()
        row["torque"] = res["torque"].round(9).tolist()
    if progress:
        print(
            f"{env_id} {dt:g} s {task} seed {seed}: {1000 * res['rms']:.2f} mm "
            f"(best policy {1000 * res['warm_start_rms']:.2f} mm; kept starts "
            f"{'/'.join(res['warm_start'])}), "
            f"{time.perf_counter() - start:.0f} s",
            flush=True,
        )
    return row


def compute(episodes, progress: bool = True, jobs=1, scheduler=None) -> list[dict[str, Any]]:
    """Solve every ``(env_id, control_dt, task, seed)`` (:func:`solve`), on ``jobs`` processes
    or a Dask cluster (:func:`studies.common.parallel.run_map`)."""
    work = [(*episode, progress) for episode in episodes]
    return run_map(solve, work, jobs, scheduler)


def load(path: str | Path | None = None) -> list[dict[str, Any]]:
    """The rows of an ``optimal.json`` (default: the shipped references); [] if absent."""
    path = Path(path) if path is not None else DATA_FILE
    return json.loads(path.read_text())["rows"] if path.exists() else []


def lookup(rows, env_id: str, control_dt: float, task: str, seed: int) -> dict | None:
    for row in rows:
        if (row["env"], row["task"], row["seed"]) == (env_id, task, seed) and np.isclose(
            row["control_dt"], control_dt, rtol=1e-9
        ):
            return row
    return None


def markdown(rows) -> str:
    lines = [
        "# Optimal open-loop tracking: the limit of each benchmark episode",
        "",
        "RMS tracking error (mm) of the best torque sequence under the 2.5 N m bound "
        "(`baselines.optimal_tracking`), and of the classical policies it was warm-started from.",
        "",
    ]
    header = ["env", "control_dt (s)", "task", "seed", "optimal", "LQR-tuned", "MPC", "LQR"]
    body = []
    for r in rows:
        pol = r["policy_rms"]
        status = r["status"] if isinstance(r["status"], str) else ", ".join(r["status"])
        body.append(
            [r["env"], f"{r['control_dt']:g}", r["task"], str(r["seed"])]
            + [
                f"{1000 * v:.2f}"
                for v in (r["rms_error"], pol["LQR-tuned"], pol["MPC"], pol["LQR"])
            ]
            + [status]
        )
    return "\n".join([*lines, reports.markdown_grid([*header, "IPOPT"], body)]) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m studies.limit",
        description=__doc__.split("\n\n")[0],
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--out", default="runs/limit", help="output directory")
    parser.add_argument("--envs", nargs="+", default=list(ENVS), choices=ENVS, help="env ids")
    parser.add_argument(
        "--control-dts", nargs="+", type=float, default=list(CONTROL_DTS), help="periods, s"
    )
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=TASKS, help="tasks")
    parser.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS), help="step seeds")
    add_arguments(parser)
    ns = parser.parse_args(argv)
    for dt in ns.control_dts:
        if not 0.01 <= dt <= 1.0:
            parser.error(f"control_dts must be in [0.01, 1] s, got {dt!r}")
    try:
        check_jobs(ns.jobs)
    except ValueError as exc:
        parser.error(str(exc))
    todo = episodes(ns.envs, ns.control_dts, ns.tasks, ns.seeds)
    try:
        rows = compute(todo, jobs=ns.jobs, scheduler=ns.scheduler)
    except OSError as exc:  # no scheduler at that address
        parser.error(f"scheduler {ns.scheduler!r} cannot be reached: {exc}")
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "optimal.json").write_text(json.dumps({"rows": rows}) + "\n")
    (out / "optimal.md").write_text(markdown(rows))
    print(f"{len(rows)} episodes; results in {out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
