"""Training environments: randomized ("mixed") tasks, SB3 vector envs of SphereRoll and the
training-only wrappers (reward shaping, action scale).

``task="mixed"`` trains on all three built-in tasks at once. It is stratified rather than drawn
per episode: :class:`MixedTaskVectorEnv` splits its sub-envs into one native SphereRoll vector
env per task (``step``, ``line``, ``circle``, as even as possible), so every batch holds the
three tasks in fixed proportion while each sub-env still draws a new random path of its task at
every reset. Nothing in ``sphere_env`` changes; each group runs at native speed.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor

import sphere_env  # noqa: F401  (registers the env ids)
from sphere_env.checks import is_integer
from sphere_env.trajectories import TASKS

from .hyperparameters import action_curve, mapped_action
from .vec_adapter import GymnasiumVecEnvAdapter

__all__ = [
    "MixedTaskVectorEnv",
    "TRAIN_TASKS",
    "VecActionScale",
    "VecRewardScale",
    "make_sb3_env",
    "make_vector_env",
]

#: Values of ``task`` accepted by the training tools.
TRAIN_TASKS = (*TASKS, "mixed")


def check_task(task: str) -> str:
    if task not in TRAIN_TASKS:
        raise ValueError(f"task must be one of {TRAIN_TASKS}, got {task!r}")
    return task


def _split(n: int, parts: int) -> list[int]:
    return [n // parts + (1 if k < n % parts else 0) for k in range(parts)]


class MixedTaskVectorEnv(VectorEnv):
    """Sub-envs of several tasks side by side: one native vector env per task.

    Parameters
    ----------
    env_id : str
        A SphereRoll id with a vector entry point, e.g. ``"SphereRoll-v1"``.
    num_envs : int
        Total sub-envs, at least ``len(tasks)``; split as evenly as possible, in the order of
        ``tasks`` (sub-envs ``0 .. n0-1`` run ``tasks[0]`` and so on).
    tasks : sequence of str
        Task names, default ``("step", "line", "circle")``.
    **kwargs
        Passed to every group's ``gym.make_vec`` (``control_dt``, ``params``, ...).

    Notes
    -----
    ``reset(seed=s)`` seeds global sub-env ``i`` with ``s + i``. Autoreset mode is
    ``NEXT_STEP``, as in each group. ``reset(options={"reset_mask": m})`` resets the sub-envs
    in ``m`` through each group's own partial reset (episodes that end early, e.g. when the
    3D robot's simulation becomes unstable, finish at different steps).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, env_id: str, num_envs: int, tasks=TASKS, **kwargs):
        tasks = tuple(tasks)
        for task in tasks:
            if task not in TASKS:
                raise ValueError(f"tasks must be drawn from {TASKS}, got {task!r}")
        if not is_integer(num_envs) or num_envs < len(tasks):
            raise ValueError(
                f"num_envs must be an integer >= len(tasks) = {len(tasks)}, got {num_envs!r}"
            )
        self.tasks = tasks
        self.num_envs = int(num_envs)
        self.groups = [
            gym.make_vec(env_id, num_envs=n, task=task, **kwargs)
            for task, n in zip(tasks, _split(self.num_envs, len(tasks)), strict=True)
        ]
        bounds = np.cumsum([0] + [g.num_envs for g in self.groups])
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        self.task_of_env = np.repeat(np.array(tasks), [g.num_envs for g in self.groups])
        first = self.groups[0]
        self.single_observation_space = first.single_observation_space
        self.single_action_space = first.single_action_space
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, self.num_envs
        )
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.control_dt = getattr(first, "control_dt", None)

    def _merge(self, results):
        obs = np.concatenate([r[0] for r in results])
        info = self._merge_infos([r[-1] for r in results])
        if len(results[0]) == 2:
            return obs, info
        rewards, terminated, truncated = (
            np.concatenate([r[k] for r in results]) for k in (1, 2, 3)
        )
        return obs, rewards, terminated, truncated, info

    def _merge_infos(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        merged: dict[str, Any] = {}
        keys = set().union(*infos)
        for key in keys:
            if key.startswith("_") and key[1:] in keys:
                continue
            parts, masks = [], []
            for info, group in zip(infos, self.groups, strict=True):
                n = group.num_envs
                if key in info:
                    parts.append(np.asarray(info[key]))
                    masks.append(np.asarray(info.get(f"_{key}", np.ones(n, dtype=bool))))
                else:
                    parts.append(None)
                    masks.append(np.zeros(n, dtype=bool))
            template = next(p for p in parts if p is not None)
            parts = [
                np.zeros((g.num_envs, *template.shape[1:]), template.dtype) if p is None else p
                for p, g in zip(parts, self.groups, strict=True)
            ]
            merged[key] = np.concatenate(parts)
            merged[f"_{key}"] = np.concatenate(masks)
        return merged

    def _seeds(self, seed) -> list:
        if seed is None:
            return [None] * len(self.groups)
        if is_integer(seed):
            return [[int(seed) + i for i in range(s.start, s.stop)] for s in self.slices]
        seed = list(seed)
        if len(seed) != self.num_envs:
            raise ValueError(
                f"seed must be an int, None or a list of {self.num_envs} seeds, got {seed!r}"
            )
        return [seed[s] for s in self.slices]

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        options = {} if options is None else dict(options)
        mask = options.pop("reset_mask", None)
        seeds = self._seeds(seed)
        if mask is None:
            pairs = zip(self.groups, seeds, strict=True)
            results = [g.reset(seed=s, options=options or None) for g, s in pairs]
            return self._merge(results)
        mask = np.asarray(mask)
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},)")
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)
        infos = []
        for group, sl, s in zip(self.groups, self.slices, seeds, strict=True):
            part = mask[sl]
            if part.any():
                # a group resets whole, or its masked sub-envs (the groups' own partial reset)
                group_options = options if part.all() else {**options, "reset_mask": part}
                group_obs, info = group.reset(seed=s, options=group_options or None)
                obs[sl] = group_obs
            else:
                info = {}
            infos.append(info)
        return obs, self._merge_infos(infos)

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {actions.shape}")
        pairs = zip(self.groups, self.slices, strict=True)
        return self._merge([g.step(actions[sl]) for g, sl in pairs])

    def close_extras(self, **kwargs):
        for group in self.groups:
            group.close()


def make_vector_env(env_id: str, task: str, num_envs: int, **kwargs) -> VectorEnv:
    """A Gymnasium vector env of ``env_id`` running ``task`` (``"mixed"`` included)."""
    check_task(task)
    if task == "mixed":
        return MixedTaskVectorEnv(env_id, num_envs, **kwargs)
    return gym.make_vec(env_id, num_envs=num_envs, task=task, **kwargs)


def make_sb3_env(env_id: str, task: str, num_envs: int, monitor: bool = True, **kwargs) -> VecEnv:
    """An SB3 ``VecEnv`` (adapter, optionally with ``VecMonitor``) of :func:`make_vector_env`."""
    env: VecEnv = GymnasiumVecEnvAdapter(make_vector_env(env_id, task, num_envs, **kwargs))
    if monitor:
        env = VecMonitor(env)
    return env


class VecRewardScale(VecEnvWrapper):
    """Reward shaping for training: ``scale * (r - control_dt * (w e^2 + k max(0, |t| - t0)))``.

    ``scale`` multiplies the env's reward (SAC's entropy bonus competes with the reward scale);
    ``squared_error_weight`` ``w`` (1/m) adds a penalty on the squared tracking error ``e``
    (``info["tracking_error"]``), which weighs large errors (the start from rest) more, as the
    RMS error does; ``tilt_weight`` ``k`` (m/rad) penalizes the 3D robot's axle tilt ``t``
    (``info["axle_tilt"]``) beyond ``tilt_free`` ``t0`` (rad). All default to no change.
    """

    def __init__(
        self,
        venv: VecEnv,
        scale: float = 1.0,
        squared_error_weight: float = 0.0,
        control_dt: float = 0.0,
        tilt_weight: float = 0.0,
        tilt_free: float = math.radians(40.0),
    ):
        super().__init__(venv)
        self.scale = float(scale)
        self.squared_error_weight = float(squared_error_weight)
        self.control_dt = float(control_dt)
        self.tilt_weight = float(tilt_weight)
        self.tilt_free = float(tilt_free)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        if self.squared_error_weight:
            err = np.array([info.get("tracking_error", 0.0) for info in infos])
            rewards = rewards - self.control_dt * self.squared_error_weight * err**2
        if self.tilt_weight:
            tilt = np.abs([info.get("axle_tilt", 0.0) for info in infos])
            excess = np.maximum(0.0, tilt - self.tilt_free)
            rewards = rewards - self.control_dt * self.tilt_weight * excess
        return obs, (rewards * self.scale).astype(np.float32), dones, infos


class VecActionScale(VecEnvWrapper):
    """The agent's action ``a`` in [-1, 1] reaches the env as ``scale * a`` (``curve``
    ``"linear"``) or ``scale * a + (1 - scale) * a**3`` (``"cubic"``).

    ``scale`` in (0, 1] shrinks the torque range the agent acts in (to ``scale * max_torque``)
    or, with the cubic curve, the slope of the map at zero while the full range stays: its
    random warm-up actions and its exploration noise shrink with it. Exported agents store
    ``action_scale`` and ``action_curve`` and map their action the same way.
    """

    def __init__(self, venv: VecEnv, scale: float = 1.0, curve: str = "linear"):
        super().__init__(venv)
        self.scale = float(scale)
        self.curve = action_curve({"action_curve": curve})

    def reset(self):
        return self.venv.reset()

    def step_async(self, actions):
        self.venv.step_async(mapped_action(np.asarray(actions), self.scale, self.curve))

    def step_wait(self):
        return self.venv.step_wait()
