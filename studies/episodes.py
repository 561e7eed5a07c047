"""Episodes of one policy on one env, task and control period, and their metrics.

Shared by the benchmark and the training-seed study: one episode per evaluation seed, all at
once in the native vector env where there is one, recorded as :func:`baselines.rollout` does.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import registry

import sphere_env  # noqa: F401  (registers the ids)
from baselines.metrics import rollout, step_metrics, torque_metrics, tracking_metrics
from sphere_env.trajectories import PAPER_CIRCLE

__all__ = [
    "FAIL_ERROR",
    "episode_metrics",
    "has_vector",
    "run_episodes",
    "run_single",
    "run_vector",
    "task_argument",
]

#: A run counts as failed when its error ever exceeds this (m).
FAIL_ERROR = 1.0


def task_argument(task: str):
    return PAPER_CIRCLE if task == "paper_circle" else task


def run_vector(env_id, control_dt, task, seeds, policy, env_kwargs, info_keys=()) -> list[dict]:
    """One episode per seed, all at once in the native vector env; records like ``rollout``.

    ``info_keys``: further ``info`` entries to record per step (reset included), e.g. the 3D
    env's ``"axle_tilt"``."""
    venv = gym.make_vec(
        env_id, num_envs=len(seeds), task=task_argument(task), control_dt=control_dt, **env_kwargs
    )
    obs, info = venv.reset(seed=[int(s) for s in seeds])
    n = len(seeds)
    pos, ref, err, torque = [info["position"]], [info["reference"]], [info["tracking_error"]], []
    extra = {key: [info[key]] for key in info_keys}
    nonfinite = np.array(info["nonfinite"], dtype=bool)
    warnings = np.asarray(info.get("mujoco_warnings", np.zeros(n)), dtype=float)
    length = np.zeros(n, dtype=int)  # steps of each episode (they may end at different steps)
    done = np.zeros(n, dtype=bool)
    state, start = None, np.ones(n, dtype=bool)
    while not done.all():
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros(n, dtype=bool)
        obs, _, terminated, truncated, info = venv.step(action)
        live = ~done
        pos.append(info["position"])
        ref.append(info["reference"])
        err.append(info["tracking_error"])
        torque.append(info["torque"])
        for key in info_keys:
            extra[key].append(info[key])
        nonfinite |= live & np.asarray(info["nonfinite"], dtype=bool)
        if "mujoco_warnings" in info:
            warnings = np.where(live, info["mujoco_warnings"], warnings)
        length += live
        done |= np.asarray(terminated | truncated, dtype=bool)
    venv.close()
    pos, ref, torque = np.array(pos), np.array(ref), np.array(torque)
    out = []
    for i in range(n):
        k = length[i]
        rec = {
            "position": pos[: k + 1, i],
            "reference": ref[: k + 1, i],
            "torque": torque[:k, i],
            "dt": control_dt,
            "nonfinite": bool(nonfinite[i]),
            **{key: np.asarray(values)[: k + 1, i] for key, values in extra.items()},
        }
        if "mujoco_warnings" in info:  # the 3D env counts them instead of printing them
            rec["mujoco_warnings"] = int(warnings[i])
        out.append(rec)
    return out


def run_single(env_id, control_dt, task, seeds, policy, env_kwargs) -> list[dict]:
    """One episode per seed in a single env (for envs without a native vector env)."""
    env = gym.make(env_id, task=task_argument(task), control_dt=control_dt, **env_kwargs)
    out = []
    for seed in seeds:
        rec = rollout(env, policy, seed=int(seed))
        out.append(
            {
                "position": rec["position"],
                "reference": rec["reference"],
                "torque": rec["torque"],
                "dt": control_dt,
                "nonfinite": bool(rec["nonfinite"]),
                # the 3D env counts MuJoCo's instability warnings instead of printing them
                "mujoco_warnings": getattr(env.unwrapped, "mujoco_warnings", None),
            }
        )
    env.close()
    return out


def has_vector(env_id: str) -> bool:
    return registry[env_id].vector_entry_point is not None


def episode_metrics(rec: dict, task: str) -> dict[str, float]:
    """Tracking, torque and (step task) step-response metrics of one recorded episode."""
    out = tracking_metrics(rec["position"], rec["reference"])
    out.update(torque_metrics(rec["torque"], rec["dt"]))
    out["failed"] = bool(rec["nonfinite"] or not out["max_error"] < FAIL_ERROR)
    if rec.get("mujoco_warnings") is not None:
        out["mujoco_warnings"] = int(rec["mujoco_warnings"])
    if task == "step":
        start, target = rec["position"][0], rec["reference"][0]
        dist = float(np.linalg.norm(target - start))
        toward = (rec["position"] - start) @ ((target - start) / dist)
        time_s = np.arange(len(toward)) * rec["dt"]
        sm = step_metrics(time_s, toward, dist)
        out.update({k: sm[k] for k in ("rise_time", "overshoot", "settling_time")})
    return out


def run_episodes(env_id, control_dt, task, seeds, policy, env_kwargs=None) -> list[dict]:
    """One episode per seed, in the native vector env if ``env_id`` has one."""
    runner = run_vector if has_vector(env_id) else run_single
    return runner(env_id, control_dt, task, seeds, policy, env_kwargs or {})
