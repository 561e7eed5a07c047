"""Batched SphereRoll3D: ``gym.make_vec("SphereRoll3D-v1", num_envs=N)``, stepped on threads."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import checks
from ..episode import vector_reset_arguments
from .env import SphereRoll3DEnv

__all__ = ["SphereRoll3DVectorEnv"]

#: With fewer MuJoCo steps per env step, the default is one thread: the Python between the
#: steps then dominates, and threads only add their hand-over (docs: the speed page).
MIN_SUBSTEPS_FOR_THREADS = 10


#: Environment variable: the cores the default ``threads`` may use (default: all of them). A
#: program that runs several vector envs at once in worker processes sets it per worker.
THREADS_VARIABLE = "SPHEREROLL_THREADS"


def _cores() -> int:
    value = os.environ.get(THREADS_VARIABLE)
    if value is None:
        return os.cpu_count() or 1
    if not value.isdigit() or int(value) < 1:
        raise ValueError(f"{THREADS_VARIABLE} must be an integer >= 1, got {value!r}")
    return int(value)


class SphereRoll3DVectorEnv(VectorEnv):
    """``num_envs`` SphereRoll3D robots, each with its own ``MjData``, stepped on threads.

    MuJoCo's ``mj_step`` releases Python's GIL, so the sub-envs of one thread integrate while
    another thread runs Python: with ``threads`` workers the batch steps up to ``threads``
    times as fast as one env (``python scripts/bench_robot3d.py --vector`` measures it). Each
    sub-env is a :class:`~sphere_env.robot3d.SphereRoll3DEnv` built with the same arguments,
    so it is step for step the single env with the same seed.

    Autoreset mode is NEXT_STEP: the step after an episode ends resets that sub-env, ignores
    its action and returns its first observation with reward 0. ``reset(seed=s)`` seeds
    sub-env ``i`` with ``s + i`` (or ``seed[i]`` for a list). ``reset(options=...)`` takes
    ``"trajectory"``, ``"initial_state"`` (shape (8,) or (num_envs, 8)) and ``"reset_mask"``
    (a boolean array: reset only those sub-envs). ``info`` has the single env's keys, batched,
    each with its ``"_key"`` mask.

    Parameters
    ----------
    num_envs : int
        Number of robots.
    threads : int, optional
        Worker threads (default: the CPU count, or ``$SPHEREROLL_THREADS``, at most
        ``num_envs``, when an env step is at least :data:`MIN_SUBSTEPS_FOR_THREADS` MuJoCo
        steps, else 1); 1 steps in the caller's thread. The results do not depend on it.
    **kwargs
        The arguments of :class:`~sphere_env.robot3d.SphereRoll3DEnv` (``render_mode`` must
        be None).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, threads: int | None = None, **kwargs: Any):
        n = checks.integer(num_envs, "num_envs")
        if kwargs.get("render_mode") is not None:
            raise ValueError("render_mode must be None for the vector env; render a single env")
        if threads is not None:
            threads = checks.integer(threads, "threads", 1, n)
        self.envs = [SphereRoll3DEnv(**kwargs) for _ in range(n)]
        first = self.envs[0]
        if threads is None:
            # a few MuJoCo steps per env step are too short to pay for waking the threads
            many = first.substeps >= MIN_SUBSTEPS_FOR_THREADS
            threads = min(_cores(), n) if many else 1
        self.num_envs = n
        self.threads = threads
        self.render_mode = None
        self.control_dt = first.control_dt
        self.physics_dt = first.physics_dt
        self.frame = first.frame
        self.model = first.model
        self.params = first.params
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        # contiguous chunks, one per worker
        self._chunks = [c.tolist() for c in np.array_split(np.arange(n), threads) if len(c)]
        self._pool = ThreadPoolExecutor(threads) if threads > 1 else None
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, *self.single_observation_space.shape), dtype=np.float32)
        self._rewards = np.zeros(n)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._infos: list[dict[str, Any] | None] = [None] * n

    # -- helpers ---------------------------------------------------------------------------
    def _map(self, work) -> None:
        """Run ``work(chunk)`` for every chunk, on the worker threads."""
        if self._pool is None:
            work(self._chunks[0])
            return
        for future in [self._pool.submit(work, chunk) for chunk in self._chunks]:
            future.result()  # re-raises a worker's exception here

    def _batched_info(self) -> dict[str, Any]:
        keys = self._infos[0].keys()
        info = {key: np.array([inf[key] for inf in self._infos]) for key in keys}
        mask = np.ones(self.num_envs, dtype=np.bool_)
        info.update({f"_{key}": mask for key in keys})
        return info

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        n = self.num_envs
        seeds, mask, initial, options = vector_reset_arguments(n, seed, options)
        options = {key: options[key] for key in ("trajectory",) if key in options}
        for i in np.flatnonzero(mask):
            env_options = dict(options)
            if initial is not None:
                env_options["initial_state"] = initial[i]
            self._obs[i], self._infos[i] = self.envs[i].reset(seed=seeds[i], options=env_options)
        self._autoreset[mask] = False
        return self._obs.copy(), self._batched_info()

    def step(self, actions):
        n = self.num_envs
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got {actions.shape}")
        resetting = self._autoreset.copy()
        if not np.all(np.isfinite(actions[~resetting])):
            raise ValueError("actions must be finite")

        stepping = np.flatnonzero(~resetting)
        for i in stepping:  # checks and motors, in this thread
            self.envs[i]._begin_step(actions[i])

        def integrate(chunk: list[int]) -> None:
            for i in chunk:
                if not resetting[i]:
                    env = self.envs[i]
                    mujoco.mj_step(env.mj_model, env.mj_data, env.substeps)

        self._map(integrate)  # MuJoCo releases the GIL: the chunks integrate in parallel
        for i in stepping:
            obs, reward, term, trunc, self._infos[i] = self.envs[i]._end_step()
            self._obs[i], self._rewards[i] = obs, reward
            self._terminated[i], self._truncated[i] = term, trunc
        for i in np.flatnonzero(resetting):
            self._obs[i], self._infos[i] = self.envs[i].reset()
            self._rewards[i] = 0.0
            self._terminated[i] = self._truncated[i] = False
        self._autoreset = self._terminated | self._truncated
        return (
            self._obs.copy(),
            self._rewards.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            self._batched_info(),
        )

    def close_extras(self, **kwargs: Any) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for env in self.envs:
            env.close()

    def get_attr(self, name: str):
        """The attribute ``name`` of every sub-env, as a tuple."""
        return tuple(getattr(env, name) for env in self.envs)
