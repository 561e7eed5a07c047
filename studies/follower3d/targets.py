"""Policies on the full 3D robot against the path-following targets (SphereRoll3D-v1).

For each policy (the 3D path follower, the heading-frame LQR, the shipped PPO agent of
SphereRoll-v1 as it is and the one fine-tuned on SphereRoll3D-v1, where one is shipped for the
control period), each control period and each robot (the paper's and four others; the agents
only on the paper's), it runs the random benchmark tasks (steps of 0.1-0.5 m in
any direction, lines in any direction, circles either way round; seeds 0-9) and the paper's
circle on SphereRoll3D-v1, and checks every episode against the targets:

- a step ends within 5 cm of its target; a path is tracked to 5 cm RMS after its first 3 s;
- the axle never tilts past 60 deg, the slip speed stays under 1e-3 m/s and MuJoCo stays
  stable (no instability warning);
- the paper circle is tracked to 2 cm RMS.

It writes ``targets.md`` (episodes meeting all targets per task, and the medians), ``runs.csv``
(one row per episode, with the start direction of the reference relative to the rolling
direction) into ``--out`` (default ``runs/follower3d``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401  (registers the ids)
from sphere_env.cli import HelpFormatter

from ..common import reports
from ..common.episodes import run_vector, task_argument
from ..common.parallel import add_arguments, check_jobs, run_map
from ..common.policies import make_policy

ENV_ID = "SphereRoll3D-v1"
#: Follower3D, the heading-frame LQR, the PPO agent of SphereRoll-v1 as it is, the PPO agent
#: fine-tuned on SphereRoll3D-v1.
POLICIES = ("Follower3D", "LQR", "PPO", "PPO-3D")
TASKS = ("step", "line", "circle", "paper_circle")
#: Robots besides the paper's: (name, SphereParams fields).
ROBOTS = {
    "paper's robot": {},
    "masses +20 %": {"sphere_mass": 3.6, "pendulum_mass": 2.4},
    "masses -20 %": {"sphere_mass": 2.4, "pendulum_mass": 1.6},
    "radius 0.25 m": {"radius": 0.25},
    "pendulum 0.1 m": {"pendulum_length": 0.1},
}
MAX_STEP_ERROR, MAX_PATH_RMS, MAX_PAPER_RMS = 0.05, 0.05, 0.02
MAX_TILT_DEG, MAX_SLIP, SETTLE_TIME = 60.0, 1e-3, 3.0


def run_batch(policy, task: str, control_dt: float, seeds, params: dict) -> list[dict]:
    """One episode per seed in the vector env; the per-episode figures the targets need."""
    task_arg = task_argument(task)
    records = run_vector(
        ENV_ID, control_dt, task, seeds, policy, {"params": params}, ("axle_tilt", "slip_speed")
    )
    rows = []
    for seed, rec in zip(seeds, records, strict=True):
        err = np.linalg.norm(rec["reference"] - rec["position"], axis=1)
        late = err[np.arange(len(err)) * control_dt >= SETTLE_TIME]
        row = {
            "seed": int(seed),
            "start_direction_deg": _start_direction(task_arg, int(seed)),
            "final_error_m": float(err[-1]),
            "rms_m": float(np.sqrt(np.mean(err**2))),
            # an episode that ended before 3 s (MuJoCo unstable) never settled
            "rms_after_3s_m": float(np.sqrt(np.mean(late**2))) if len(late) else math.inf,
            "max_tilt_deg": float(np.degrees(np.max(np.abs(rec["axle_tilt"])))),
            "max_slip_m_s": float(np.max(rec["slip_speed"])),
            "mujoco_warnings": rec["mujoco_warnings"],
            "ended_early": rec["nonfinite"],  # the 3D env ends an episode only then
        }
        row["meets_targets"] = meets_targets(row, task)
        rows.append(row)
    return rows


def _start_direction(task, seed: int) -> float:
    """Angle (deg) of the reference's first motion (or of the target) from the rolling
    direction the robot starts in (ground +y), positive toward +x. The path is drawn as the
    3D env draws it: the decoupled env, whose tasks it shares, resets without MuJoCo."""
    env = gym.make("SphereRoll-v1", task=task)
    env.reset(seed=seed)
    trajectory = env.unwrapped.trajectory
    position, velocity, _ = trajectory(0.0)
    start = getattr(trajectory, "initial_position", position)
    direction = velocity if np.hypot(*velocity) > 1e-9 else position - start
    return float(np.degrees(np.arctan2(direction[0], direction[1])))


def meets_targets(row: dict, task: str) -> bool:
    if task == "step":
        tracked = row["final_error_m"] < MAX_STEP_ERROR
    elif task == "paper_circle":
        tracked = row["rms_m"] <= MAX_PAPER_RMS
    else:
        tracked = row["rms_after_3s_m"] < MAX_PATH_RMS
    return bool(
        tracked
        and row["max_tilt_deg"] < MAX_TILT_DEG
        and row["max_slip_m_s"] < MAX_SLIP
        and row["mujoco_warnings"] == 0
        and not row["ended_early"]
    )


def run_cell(name, dt, robot, task, seeds, pretrained_dir=None) -> list[dict]:
    """One policy, control period, robot and task: a row per episode (none where the policy
    has no version for them)."""
    params = ROBOTS[robot]
    policy = make_policy(name, ENV_ID, dt, params, pretrained_dir=pretrained_dir)
    if policy is None:
        return []
    batch = run_batch(policy, task, dt, [0] if task == "paper_circle" else seeds, params)
    return [{"policy": name, "control_dt": dt, "robot": robot, "task": task, **r} for r in batch]


def run(
    policies, control_dts, robots, seeds, pretrained_dir=None, jobs=1, scheduler=None
) -> list[dict]:
    """Every cell (:func:`run_cell`), on ``jobs`` processes or a Dask cluster
    (:func:`studies.common.parallel.run_map`)."""
    work = [
        (name, dt, robot, task, list(seeds), pretrained_dir)
        for name in policies
        for dt in control_dts
        for robot in robots
        for task in TASKS
    ]
    return [row for rows in run_map(run_cell, work, jobs, scheduler) for row in rows]


def summary_table(rows: list[dict]) -> str:
    """Episodes meeting every target, per policy, control period, robot and task."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault((row["policy"], row["control_dt"], row["robot"]), []).append(row)
    body = []
    for (policy, dt, robot), group in groups.items():
        cells = []
        for task in ("step", "line", "circle"):
            part = [r for r in group if r["task"] == task]
            ok = sum(r["meets_targets"] for r in part)
            key = "final_error_m" if task == "step" else "rms_after_3s_m"
            median = np.median([r[key] for r in part]) * 1e3
            cells.append(f"{ok}/{len(part)} (median {median:.0f} mm)")
        paper = next(r for r in group if r["task"] == "paper_circle")
        mark = "" if paper["meets_targets"] else " *"
        cells.append(f"{paper['rms_m'] * 1e3:.1f}{mark}")
        body.append([policy, f"{dt:g}", robot, *cells])
    header = ["policy", "control_dt (s)", "robot", "steps", "lines", "circles"]
    return reports.markdown_grid([*header, "paper circle (mm)"], body)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m studies.follower3d",
        formatter_class=HelpFormatter,
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("--out", default="runs/follower3d", help="output directory")
    parser.add_argument(
        "--policies", nargs="+", default=list(POLICIES), help=f"of {list(POLICIES)}"
    )
    parser.add_argument("--control-dts", nargs="+", type=float, default=[0.01, 0.1, 0.15])
    parser.add_argument(
        "--robots", nargs="+", default=list(ROBOTS), help=f"of {list(ROBOTS)}".replace("%", "%%")
    )
    parser.add_argument("--seeds", nargs="+", type=int, default=list(range(10)))
    parser.add_argument("--pretrained-dir", default=None, help="directory of agents")
    add_arguments(parser)
    ns = parser.parse_args(argv)
    for policy in ns.policies:
        if policy not in POLICIES:
            parser.error(f"policies must be drawn from {list(POLICIES)}, got {policy!r}")
    for robot in ns.robots:
        if robot not in ROBOTS:
            parser.error(f"robots must be drawn from {list(ROBOTS)}, got {robot!r}")
    try:
        check_jobs(ns.jobs)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        rows = run(
            ns.policies,
            ns.control_dts,
            ns.robots,
            ns.seeds,
            ns.pretrained_dir,
            jobs=ns.jobs,
            scheduler=ns.scheduler,
        )
    except OSError as exc:  # no scheduler at that address
        parser.error(f"scheduler {ns.scheduler!r} cannot be reached: {exc}")
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    reports.write_csv(out / "runs.csv", rows)
    table = summary_table(rows)
    (out / "targets.md").write_text(
        "# Policies on SphereRoll3D-v1 against the path-following targets\n\n"
        "Episodes meeting every target (step within 5 cm at the end / path within 5 cm RMS "
        "after 3 s, axle tilt < 60 deg, slip < 1e-3 m/s, MuJoCo stable), seeds 0-9; paper "
        "circle RMS (* = a target missed).\n\n" + table + "\n"
    )
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
