"""Episodes of one policy on one env, task and control period, and their metrics.

Shared by the studies: one episode per evaluation seed, all at once in the native vector env
where there is one, run by :mod:`sphere_env.rollout`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import registry

import sphere_env  # noqa: F401  (registers the ids)
from baselines.metrics import step_metrics, torque_metrics, tracking_metrics
from sphere_env.rollout import rollout, rollout_vector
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
    """One episode per seed, all at once in the native vector env
    (:func:`sphere_env.rollout.rollout_vector`); ``task`` may be ``"paper_circle"``."""
    return rollout_vector(
        env_id, seeds, policy, control_dt, info_keys, task=task_argument(task), **env_kwargs
    )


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
