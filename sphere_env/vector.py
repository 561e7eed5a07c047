"""Native batched SphereRoll environment: ``gym.make_vec("SphereRoll-v0", num_envs=N)``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _kernels as kn
from . import checks
from .config import ConfiguredEnv, EnvConfig
from .dynamics import check_model, model_constants
from .episode import episode_setup, noisy_observation, randomized_plant, vector_reset_arguments
from .observation_reward import OBS_DIM, OBS_HIGH
from .trajectories import as_trajectory, evaluate

__all__ = ["SphereRollVectorEnv"]

# Below this many envs one thread beats the cost of waking the others.
PARALLEL_THRESHOLD = 64


class SphereRollVectorEnv(ConfiguredEnv, VectorEnv):
    """``num_envs`` SphereRoll robots stepped together in compiled code.

    Same arguments, spaces, rewards and ``info`` keys as
    :class:`~sphere_env.sphere_roll.SphereRollEnv` (``info`` values batched, each with its
    ``"_key"`` mask). Autoreset mode is NEXT_STEP: the step after an episode ends resets that
    sub-env, ignores its action and returns its first observation with reward 0.

    ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (or ``seed[i]`` for a list), so each
    sub-env matches a single env reset with that seed, step for step, through autoresets.
    ``reset(options=...)`` takes ``"trajectory"`` (for every sub-env reset), ``"initial_state"``
    (shape (8,) or (num_envs, 8)) and ``"reset_mask"`` (a boolean array: reset only those
    sub-envs, Gymnasium's partial reset; the others keep their state and last observation).

    Keyword arguments: ``num_envs``, ``model``, ``parallel`` (spread the envs over threads;
    default: from 64 envs on) and the fields of :class:`~sphere_env.config.EnvConfig`.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        model: str = "paper",
        render_mode: str | None = None,
        parallel: bool | None = None,
        **kwargs: Any,
    ):
        n = checks.integer(num_envs, "num_envs")
        if render_mode is not None:
            raise ValueError(
                "render_mode must be None for the vector env; render a single SphereRollEnv"
            )
        self.model = check_model(model)
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.num_envs = n
        self.render_mode = None
        self._k = model_constants(self.params, self.model)
        self._consts = np.tile(kn.kernel_constants(self._k, self.config), (n, 1))
        self._drawn = {name: np.zeros(n) for name in (self.randomize or {})}
        parallel = n >= PARALLEL_THRESHOLD if parallel is None else parallel
        self._kernel = kn.step_parallel if parallel else kn.step_serial

        self.single_observation_space = spaces.Box(-OBS_HIGH, OBS_HIGH, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)

        self._rows, self._flags = kn.buffers(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._last_obs = np.zeros((n, OBS_DIM), dtype=np.float32)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self.trajectories: list = [None] * n

    # -- helpers ---------------------------------------------------------------------------
    def _reset_one(self, i: int, trajectory=None, initial_state=None) -> None:
        traj, state, path_params, custom = episode_setup(
            self.task, trajectory, initial_state, self._rngs[i], self._k
        )
        if self.randomize:
            self._consts[i], values = randomized_plant(self.config, self.model, self._rngs[i])
            for name, value in values.items():
                self._drawn[name][i] = value
        self.trajectories[i] = traj
        row = self._rows[i]
        row[kn.STATE] = state
        row[kn.PATH] = path_params
        row[kn.TORQUE] = 0.0
        row[kn.T_NEXT] = 0.0
        self._flags[i, kn.CUSTOM] = custom
        self._flags[i, kn.FINITE] = True
        self._steps[i] = 0
        if custom:
            row[kn.REF] = evaluate(traj, 0.0)

    def _observations(self, rows) -> np.ndarray:
        """Fresh observations for ``rows``, the last ones returned for the others."""
        obs = self._rows[:, kn.OBS]
        if self.observation_noise > 0.0:
            for i in np.flatnonzero(rows):  # each sub-env draws from its own generator
                self._last_obs[i] = noisy_observation(obs[i], self.observation_noise, self._rngs[i])
        elif rows.all():
            self._last_obs[:] = obs  # no boolean indexing on the hot path
        else:
            self._last_obs[rows] = obs[rows]
        return self._last_obs.copy()

    def _infos(self) -> dict[str, Any]:
        rows = self._rows
        info = {
            "time": self._steps * self.control_dt,
            "q": rows[:, 0:4].copy(),
            "qd": rows[:, 4:8].copy(),
            "position": rows[:, kn.POSITION].copy(),
            "reference": rows[:, kn.REF0 : kn.REF0 + 2].copy(),
            "tracking_error": rows[:, kn.ERROR].copy(),
            "torque": rows[:, kn.TORQUE].copy(),
            "nonfinite": ~self._flags[:, kn.FINITE],
            **{f"param_{name}": values.copy() for name, values in self._drawn.items()},
        }
        mask = np.ones(self.num_envs, dtype=np.bool_)
        info.update({f"_{key}": mask for key in list(info)})
        return info

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        n = self.num_envs
        seeds, mask, initial, options = vector_reset_arguments(n, seed, options)
        trajectory = options.get("trajectory")
        if trajectory is not None:
            as_trajectory(trajectory)
        for i in np.flatnonzero(mask):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._reset_one(i, trajectory, None if initial is None else initial[i])
        self._autoreset[mask] = False
        kn.observe(self._rows, self._flags, mask, self._consts)
        return self._observations(mask), self._infos()

    def step(self, actions):
        n = self.num_envs
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got {actions.shape}")
        resetting = self._autoreset.copy()
        active = ~resetting
        if not np.all(np.isfinite(actions[active])):
            raise ValueError("actions must be finite")
        for i in np.flatnonzero(resetting):
            self._reset_one(i)
        rows = self._rows
        # resetting rows keep their T_NEXT of 0: they are observed at t = 0 below
        rows[:, kn.T_NEXT] = np.where(
            active, (self._steps + 1) * self.control_dt, rows[:, kn.T_NEXT]
        )
        for i in np.flatnonzero(active & self._flags[:, kn.CUSTOM]):
            rows[i, kn.REF] = evaluate(self.trajectories[i], rows[i, kn.T_NEXT])
        self._flags[:, kn.ACTIVE] = active
        self._kernel(rows, self._flags, actions, self._consts)
        if resetting.any():
            kn.observe(rows, self._flags, resetting, self._consts)
            rows[resetting, kn.REWARD] = 0.0
        self._steps[active] += 1
        terminated = active & ~self._flags[:, kn.FINITE]
        truncated = active & (self._steps >= self.max_steps)
        self._autoreset = terminated | truncated
        return (
            self._observations(np.ones(n, dtype=np.bool_)),
            rows[:, kn.REWARD].copy(),
            terminated,
            truncated,
            self._infos(),
        )

    @property
    def states(self) -> np.ndarray:
        """A copy of the (num_envs, 8) state array."""
        return self._rows[:, kn.STATE].copy()
