"""Native batched SphereRoll environment: ``gym.make_vec("SphereRoll-v0", num_envs=N)``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _config, _kernels
from .dynamics import check_model, model_constants
from .params import SphereParams
from .sphere_roll import episode_setup
from .trajectories import as_trajectory, evaluate

__all__ = ["SphereRollVectorEnv"]

# Below this many envs one thread beats the cost of waking the others.
PARALLEL_THRESHOLD = 64


class SphereRollVectorEnv(VectorEnv):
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
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        task="step",
        control_dt: float = 0.01,
        physics_dt: float = 0.001,
        episode_time: float | None = None,
        params: SphereParams | dict | None = None,
        model: str = "paper",
        render_mode: str | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 0.01,
        disturbance_torque=(0.0, 0.0),
        observation_noise: float = 0.0,
        parallel: bool | None = None,
    ):
        integer = isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
        if not integer or num_envs < 1:
            raise ValueError(f"num_envs must be an integer in [1, inf), got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(
                "render_mode must be None for the vector env; render a single SphereRollEnv"
            )
        self.num_envs = int(num_envs)
        self.model = check_model(model)
        _config.configure(
            self, task=task, control_dt=control_dt, physics_dt=physics_dt,
            episode_time=episode_time, params=params, error_weight=error_weight,
            effort_weight=effort_weight, disturbance_torque=disturbance_torque,
            observation_noise=observation_noise,
        )
        self.render_mode = None
        self._k = model_constants(self.params, self.model)
        parallel = self.num_envs >= PARALLEL_THRESHOLD if parallel is None else parallel
        self._kernel = _kernels.step_parallel if parallel else _kernels.step_serial

        high = _kernels.OBS_HIGH
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._state = np.zeros((n, 8))
        self._paths = np.zeros((n, 7))
        self._custom = np.zeros(n, dtype=np.bool_)
        self._refs = np.zeros((n, 6))
        self._t_next = np.zeros(n)
        self._obs = np.zeros((n, _kernels.OBS_DIM))
        self._reward = np.zeros(n)
        self._aux = np.zeros((n, _kernels.AUX_DIM))
        self._torque = np.zeros((n, 2))
        self._finite = np.ones(n, dtype=np.bool_)
        self._steps = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._last_obs = np.zeros((n, _kernels.OBS_DIM), dtype=np.float32)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self.trajectories: list = [None] * n

    # -- helpers ---------------------------------------------------------------------------
    def _reset_one(self, i: int, trajectory=None, initial_state=None) -> None:
        traj, state, path_params, custom = episode_setup(
            self.task, trajectory, initial_state, self._rngs[i], self._k
        )
        self.trajectories[i] = traj
        self._state[i] = state
        self._paths[i] = path_params
        self._custom[i] = custom
        self._torque[i] = 0.0
        self._steps[i] = 0
        self._t_next[i] = 0.0
        self._finite[i] = True
        if custom:
            self._refs[i] = evaluate(traj, 0.0)

    def _observations(self, rows) -> np.ndarray:
        """Fresh observations for ``rows``, the last ones returned for the others."""
        if self.observation_noise > 0.0:
            for i in np.flatnonzero(rows):  # each sub-env draws from its own generator
                self._last_obs[i] = _config.noisy_observation(
                    self._obs[i], self.observation_noise, self._rngs[i]
                )
        else:
            self._last_obs[rows] = self._obs[rows]
        return self._last_obs.copy()

    def _infos(self) -> dict[str, Any]:
        n = self.num_envs
        info = {
            "time": self._steps * self.control_dt,
            "q": self._state[:, :4].copy(),
            "qd": self._state[:, 4:].copy(),
            "position": self._aux[:, :2].copy(),
            "reference": self._refs[:, :2].copy(),
            "tracking_error": self._aux[:, 2].copy(),
            "torque": self._torque.copy(),
            "nonfinite": ~self._finite,
        }
        mask = np.ones(n, dtype=np.bool_)
        info.update({f"_{key}": mask for key in list(info)})
        return info

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int, None or a list of {n} seeds, got {seed!r}")
        options = _config.reset_options(options, ("trajectory", "initial_state", "reset_mask"))
        mask = options.get("reset_mask")
        if mask is None:
            mask = np.ones(n, dtype=np.bool_)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"reset_mask must be a boolean array of shape ({n},)")
        initial = options.get("initial_state")
        if initial is not None:
            initial = np.asarray(initial, dtype=np.float64)
            if initial.shape == (8,):
                initial = np.broadcast_to(initial, (n, 8))
            if initial.shape != (n, 8) or not np.all(np.isfinite(initial)):
                raise ValueError(
                    f"initial_state must be 8 finite numbers or an array ({n}, 8), "
                    f"got shape {initial.shape}"
                )
        trajectory = options.get("trajectory")
        if trajectory is not None:
            as_trajectory(trajectory)
        for i in np.flatnonzero(mask):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._reset_one(i, trajectory, None if initial is None else initial[i])
        self._autoreset[mask] = False
        _kernels.observe(
            self._state, mask, self._k, self._paths, self._custom, self._refs,
            self._t_next, self._obs, self._aux,
        )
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
        self._t_next[active] = (self._steps[active] + 1) * self.control_dt
        for i in np.flatnonzero(active & self._custom):
            self._refs[i] = evaluate(self.trajectories[i], self._t_next[i])
        self._kernel(
            self._state, actions, active, self._k, self.physics_dt, self.substeps,
            self.params.max_torque, self.disturbance_torque, self._paths, self._custom,
            self._refs, self._t_next, self._obs, self._reward, self._aux, self._torque,
            self._finite, self.weights,
        )
        if resetting.any():
            _kernels.observe(
                self._state, resetting, self._k, self._paths, self._custom, self._refs,
                self._t_next, self._obs, self._aux,
            )
            self._reward[resetting] = 0.0
        self._steps[active] += 1
        terminated = active & ~self._finite
        truncated = active & (self._steps >= self.max_steps)
        self._autoreset = terminated | truncated
        return (
            self._observations(np.ones(n, dtype=np.bool_)),
            self._reward.copy(),
            terminated,
            truncated,
            self._infos(),
        )

    @property
    def states(self) -> np.ndarray:
        """A copy of the (num_envs, 8) state array."""
        return self._state.copy()
