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

A path whose best reachable error is above 5 cm gets the target "within 1.2x of that optimum"
instead: for every random line and circle and every robot, the study solves the car model's
trajectory optimization (:func:`baselines.car_optimum.car_optimal_tracking`, the whole
reference known in advance, on a 0.1 s grid, the follower's 40 deg tilt bound) and reports its
RMS after 3 s next to each policy's. It checks each solution on MuJoCo: the plan replayed on
every robot that shares its car model (:func:`baselines.car_optimum.replay_in_mujoco`), its
RMS after 3 s and largest axle tilt reported beside the optimum. For the paper's robot it also
asks MuJoCo itself at 0.1 s: :func:`baselines.mujoco_optimum.mujoco_sampling_tracking` tracks
each path by sampling-based predictive control on the MuJoCo model, the path known in advance,
and the error it reaches is reachable (an upper bound on the best tracking, where the car
model's is an optimistic one).

It writes ``targets.md`` (episodes meeting all targets per task, and the medians),
``optimum.md`` (per episode: the car-model optimum, its replay, the MuJoCo bound and the
follower's error),
``runs.csv`` (one row per episode, with the start direction of the reference relative to the
rolling direction, the optimum, its replay and the MuJoCo bound) into ``--out`` (default
``runs/follower3d``).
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
from ..common.policies import AGENT_ENV, make_policy

ENV_ID = "SphereRoll3D-v1"
#: Follower3D, the heading-frame LQR, the PPO agent of SphereRoll-v1 as it is, the PPO agent
#: fine-tuned on SphereRoll3D-v1, the agents of SphereRoll3D-v2 (which observes the axle tilt;
#: the same robot, run on that env): an MLP and an LSTM.
POLICIES = ("Follower3D", "LQR", "PPO", "PPO-3D", "PPO-3D-tilt", "RPPO-3D-tilt")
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
#: A path's target is at least this factor times its car-model optimum; the optimum's grid (s).
OPTIMUM_FACTOR, OPTIMUM_DT = 1.2, 0.1
#: The robot and control period (s) of the MuJoCo tracking bound (a costly search per path).
BOUND_ROBOT, BOUND_DT = "paper's robot", 0.1
#: The longer search, where the default one stays above the path target.
LONG_SEARCH = {"horizon": 1.5, "samples": 32, "iterations": 3}


def run_batch(
    policy,
    task: str,
    control_dt: float,
    seeds,
    params: dict,
    env_id: str = ENV_ID,
    optimum: dict | None = None,
) -> list[dict]:
    """One episode per seed in the vector env; the per-episode figures the targets need
    (``optimum`` maps a path's seed to its car-model optimum, which its target then heeds,
    and that plan's replay on this robot: ``{"optimum": m, "replay": (m, deg)}``)."""
    task_arg = task_argument(task)
    records = run_vector(
        env_id, control_dt, task, seeds, policy, {"params": params}, ("axle_tilt", "slip_speed")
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
        if optimum is not None:
            row["car_optimum_rms_after_3s_m"] = optimum[int(seed)]["optimum"]
            replay_rms, replay_tilt = optimum[int(seed)]["replay"]
            row["car_optimum_replayed_rms_after_3s_m"] = replay_rms
            row["car_optimum_replayed_max_tilt_deg"] = replay_tilt
        row["meets_targets"] = meets_targets(row, task)
        rows.append(row)
    return rows


def _path(task, seed: int):
    """``(trajectory, episode_time)`` of a seed's episode, drawn as the 3D env draws it: the
    decoupled env, whose tasks it shares, resets without MuJoCo."""
    env = gym.make("SphereRoll-v1", task=task)
    env.reset(seed=int(seed))
    return env.unwrapped.trajectory, env.unwrapped.episode_time


def _start_direction(task, seed: int) -> float:
    """Angle (deg) of the reference's first motion (or of the target) from the rolling
    direction the robot starts in (ground +y), positive toward +x."""
    trajectory, _ = _path(task, seed)
    position, velocity, _ = trajectory(0.0)
    start = getattr(trajectory, "initial_position", position)
    direction = velocity if np.hypot(*velocity) > 1e-9 else position - start
    return float(np.degrees(np.arctan2(direction[0], direction[1])))


def car_optimum(robot: str, task: str, seeds, replay_robots=()) -> list[dict]:
    """Per seed: the RMS error after 3 s (m) of the car model's best tracking of its path
    (``optimum``) and, for each robot of ``replay_robots`` (which share ``robot``'s car
    model), that plan replayed on its MuJoCo model (``replay``: robot -> RMS after 3 s, max
    tilt in deg; :func:`baselines.car_optimum.replay_in_mujoco`)."""
    from baselines.car_optimum import car_optimal_tracking, replay_in_mujoco
    from sphere_env.trajectories import evaluate

    out = []
    for seed in seeds:
        trajectory, episode_time = _path(task, seed)
        times = np.arange(round(episode_time / OPTIMUM_DT) + 1) * OPTIMUM_DT
        reference = np.array([evaluate(trajectory, t)[:2] for t in times])
        result = car_optimal_tracking(
            reference, OPTIMUM_DT, ROBOTS[robot] or None, settle_time=SETTLE_TIME
        )
        replay = {}
        for other in replay_robots:
            check = replay_in_mujoco(
                result, trajectory, OPTIMUM_DT, ROBOTS[other] or None, settle_time=SETTLE_TIME
            )
            replay[other] = (check["rms_after_settle_m"], math.degrees(check["max_tilt_rad"]))
        out.append({"optimum": result["rms_after_settle_m"], "replay": replay})
    return out


def mujoco_bound(task: str, seed: int) -> dict:
    """The paper's robot's path ``seed`` tracked on MuJoCo with the path known
    (:func:`baselines.mujoco_optimum.mujoco_sampling_tracking` at ``BOUND_DT``): its RMS
    after 3 s (m) and largest axle tilt (deg). Where the default search stays above 5 cm, a
    longer one (``LONG_SEARCH``) runs too, and the better of the two counts."""
    from baselines.mujoco_optimum import mujoco_sampling_tracking

    params = ROBOTS[BOUND_ROBOT] or None
    best = None
    for search in ({}, LONG_SEARCH):
        result = mujoco_sampling_tracking(
            task, seed, BOUND_DT, params, settle_time=SETTLE_TIME, **search
        )
        if best is None or result["rms_after_settle_m"] < best["rms_after_settle_m"]:
            best = result
        if best["rms_after_settle_m"] < MAX_PATH_RMS:
            break
    return {"rms": best["rms_after_settle_m"], "tilt": math.degrees(best["max_tilt_rad"])}


def path_target(row: dict) -> float:
    """The RMS after 3 s (m) a path must stay under: 5 cm, or 1.2x an optimum above that."""
    return max(MAX_PATH_RMS, OPTIMUM_FACTOR * row.get("car_optimum_rms_after_3s_m", 0.0))


def meets_targets(row: dict, task: str) -> bool:
    if task == "step":
        tracked = row["final_error_m"] < MAX_STEP_ERROR
    elif task == "paper_circle":
        tracked = row["rms_m"] <= MAX_PAPER_RMS
    else:
        tracked = row["rms_after_3s_m"] < path_target(row)
    return bool(
        tracked
        and row["max_tilt_deg"] < MAX_TILT_DEG
        and row["max_slip_m_s"] < MAX_SLIP
        and row["mujoco_warnings"] == 0
        and not row["ended_early"]
    )


def run_cell(name, dt, robot, task, seeds, pretrained_dir=None, optimum=None) -> list[dict]:
    """One policy, control period, robot and task: a row per episode (none where the policy
    has no version for them); ``optimum`` maps a path's seed to its car-model optimum."""
    params = ROBOTS[robot]
    env_id = AGENT_ENV.get(name, ENV_ID)
    policy = make_policy(name, env_id, dt, params, pretrained_dir=pretrained_dir)
    if policy is None:
        return []
    seeds = [0] if task == "paper_circle" else seeds
    batch = run_batch(policy, task, dt, seeds, params, env_id, optimum)
    return [{"policy": name, "control_dt": dt, "robot": robot, "task": task, **r} for r in batch]


def run(
    policies, control_dts, robots, seeds, pretrained_dir=None, jobs=1, scheduler=None
) -> list[dict]:
    """Every cell (:func:`run_cell`), on ``jobs`` processes or a Dask cluster
    (:func:`studies.common.parallel.run_map`)."""
    from baselines.car_optimum import car_model

    # one solve per car model: robots that share radius and acceleration share the optimum;
    # each robot replays it on its own MuJoCo model
    model_of = {robot: car_model(ROBOTS[robot] or None) for robot in robots}
    sharing = {}  # car model -> its robots, the first of which solves
    for robot in robots:
        sharing.setdefault(model_of[robot], []).append(robot)
    paths = [
        (group[0], task, list(seeds), group)
        for group in sharing.values()
        for task in ("line", "circle")
    ]
    solved = {
        (robot, task): dict(zip(seeds, values, strict=True))
        for (robot, task, _, _), values in zip(
            paths, run_map(car_optimum, paths, jobs, scheduler), strict=True
        )
    }
    optimum = {
        (robot, task): {
            seed: {"optimum": value["optimum"], "replay": value["replay"][robot]}
            for seed, value in solved[sharing[model_of[robot]][0], task].items()
        }
        for robot in robots
        for task in ("line", "circle")
    }
    work = [
        (name, dt, robot, task, list(seeds), pretrained_dir, optimum.get((robot, task)))
        for name in policies
        for dt in control_dts
        for robot in robots
        for task in TASKS
    ]
    rows = [row for rows in run_map(run_cell, work, jobs, scheduler) for row in rows]
    if "Follower3D" in policies and BOUND_ROBOT in robots:  # what optimum.md shows
        bounded = [(task, seed) for task in ("line", "circle") for seed in seeds]
        bound = dict(zip(bounded, run_map(mujoco_bound, bounded, jobs, scheduler), strict=True))
        for row in rows:
            key = (row["task"], row["seed"])
            if row["robot"] == BOUND_ROBOT and key in bound:
                row["mujoco_bound_rms_after_3s_m"] = bound[key]["rms"]
                row["mujoco_bound_max_tilt_deg"] = bound[key]["tilt"]
    return rows


def optimum_table(rows: list[dict], policy: str = "Follower3D") -> str:
    """Per path episode of the paper's robot: the car-model optimum, its replay on MuJoCo and
    ``policy``'s error (RMS after 3 s, mm) at each control period."""
    mine = [r for r in rows if r["policy"] == policy and r["robot"] == "paper's robot"]
    dts = sorted({r["control_dt"] for r in mine})
    body = []
    for task in ("line", "circle"):
        part = [r for r in mine if r["task"] == task]
        for seed in sorted({r["seed"] for r in part}):
            same = {r["control_dt"]: r for r in part if r["seed"] == seed}
            first = same[dts[0]]
            cells = [
                f"{same[dt]['rms_after_3s_m'] * 1e3:.0f}{'' if same[dt]['meets_targets'] else ' *'}"
                for dt in dts
            ]
            body.append(
                [
                    task,
                    str(seed),
                    f"{first['start_direction_deg']:.0f}",
                    f"{first['car_optimum_rms_after_3s_m'] * 1e3:.1f}",
                    _replayed(first),
                    _bounded(first),
                    f"{path_target(first) * 1e3:.0f}",
                    *cells,
                ]
            )
    header = [
        "task",
        "seed",
        "start direction (deg)",
        "car-model optimum (mm)",
        "replayed on MuJoCo: mm (max tilt deg)",
        f"MuJoCo, path known, at {BOUND_DT:g} s: mm (max tilt deg)",
        "target (mm)",
    ]
    return reports.markdown_grid([*header, *(f"{policy} at {dt:g} s (mm)" for dt in dts)], body)


def _episode_cell(rms: float, tilt: float) -> str:
    """A MuJoCo episode's RMS after 3 s (mm) and largest tilt (deg), as a table cell."""
    return f"{rms * 1e3:.0f} ({tilt:.0f})" if math.isfinite(rms) else f"ended early ({tilt:.0f})"


def _replayed(row: dict) -> str:
    return _episode_cell(
        row["car_optimum_replayed_rms_after_3s_m"], row["car_optimum_replayed_max_tilt_deg"]
    )


def _bounded(row: dict) -> str:
    if "mujoco_bound_rms_after_3s_m" not in row:
        return "not run"
    return _episode_cell(row["mujoco_bound_rms_after_3s_m"], row["mujoco_bound_max_tilt_deg"])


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
    # path rows carry the car-model optimum, step rows do not: every key is a column
    columns = list(dict.fromkeys(key for row in rows for key in row))
    reports.write_csv(out / "runs.csv", rows, columns)
    import mujoco

    table = summary_table(rows)
    (out / "targets.md").write_text(
        "# Policies on SphereRoll3D-v1 against the path-following targets\n\n"
        "Episodes meeting every target (step within 5 cm at the end / path within 5 cm RMS "
        "after 3 s, or 1.2x its car-model optimum where that is above 5 cm; axle tilt < 60 "
        "deg, slip < 1e-3 m/s, MuJoCo stable), seeds 0-9; paper circle RMS (* = a target "
        "missed). PPO-3D-tilt and RPPO-3D-tilt (an LSTM) run on SphereRoll3D-v2, the same "
        f"robot with the axle tilt observed. MuJoCo {mujoco.__version__}: runs that diverge "
        "differ between MuJoCo versions.\n\n" + table + "\n"
    )
    if any(r["policy"] == "Follower3D" and r["robot"] == "paper's robot" for r in rows):
        (out / "optimum.md").write_text(
            "# The best tracking of each random path, and the follower's\n\n"
            "RMS error after 3 s on SphereRoll3D-v1's random lines and circles (seeds as run), "
            "the paper's robot. The optimum is the car model's trajectory optimization with "
            "the whole path known in advance (tilt within 40 deg; the centre's acceleration, "
            "a turn's included, within the pendulum's 45 deg steady state); its replay is that "
            "plan tracked on MuJoCo by SphereRoll3D-v1's LQR, the plan as its reference. "
            "'MuJoCo, path known' is sampling-based predictive control on the MuJoCo model "
            "with the path known (cross-entropy method at each control period of "
            f"{BOUND_DT:g} s: 16 torque sequences over 1 s refitted twice, and where that stays "
            "above 5 cm, 32 over 1.5 s refitted three times, the better counting): a real "
            "MuJoCo episode, so its error is reachable. A path's target is 5 cm, or 1.2x a "
            "car-model optimum above that (* = a target missed).\n\n" + optimum_table(rows) + "\n"
        )
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
