"""Run a Gymnasium ``VectorEnv`` as a stable-baselines3 ``VecEnv``.

The two APIs differ in how an episode ends. A Gymnasium vector env in ``NEXT_STEP`` autoreset
mode (such as ``gym.make_vec("SphereRoll-v1", num_envs=N)``) reports the last observation of an
episode and resets that sub-env on the *next* call to ``step``, ignoring its action there. SB3
expects the reset in the *same* step: the returned observation is the first one of the new
episode, ``done`` is True, and the last observation of the old episode is in
``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` says whether the
episode was cut by a time limit (so that the value of the last state is bootstrapped).

:class:`GymnasiumVecEnvAdapter` converts by resetting the finished sub-envs right away: all of
them with ``reset()`` when every sub-env has finished (seed ``None``, so each sub-env's random
generator simply goes on, as with an autoreset), otherwise with
``reset(options={"reset_mask": mask})``, Gymnasium's partial reset. A vector env that supports
neither a full reset nor ``reset_mask`` cannot be adapted when its sub-envs finish at different
steps; the adapter then raises ``RuntimeError``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

__all__ = ["GymnasiumVecEnvAdapter", "split_infos"]


def split_infos(info: dict[str, Any], num_envs: int) -> list[dict[str, Any]]:
    """Gymnasium's batched ``info`` dict as one dict per sub-env.

    A key ``k`` goes into sub-env ``i``'s dict when ``info["_k"][i]`` is True (or when there is
    no ``"_k"`` mask). Nested dicts are split the same way.
    """
    out: list[dict[str, Any]] = [{} for _ in range(num_envs)]
    for key, value in info.items():
        if key.startswith("_") and key[1:] in info:
            continue
        mask = info.get(f"_{key}")
        if isinstance(value, dict):
            parts = split_infos(value, num_envs)
            for i in range(num_envs):
                if mask is None or mask[i]:
                    out[i][key] = parts[i]
            continue
        for i in range(num_envs):
            if mask is None or mask[i]:
                out[i][key] = value[i]
    return out


class GymnasiumVecEnvAdapter(VecEnv):
    """A Gymnasium ``VectorEnv`` with ``NEXT_STEP`` autoreset seen as an SB3 ``VecEnv``.

    Parameters
    ----------
    venv : gymnasium.vector.VectorEnv
        The vector env; its ``metadata["autoreset_mode"]`` must be ``NEXT_STEP`` (the
        Gymnasium default, assumed when the key is missing).

    Notes
    -----
    ``seed(s)`` (as SB3 calls it) makes the next ``reset()`` seed sub-env ``i`` with ``s + i``,
    exactly as ``DummyVecEnv`` does, so a ``DummyVecEnv`` of single envs and this adapter give
    the same observations, rewards, dones and infos for the same actions whenever the single
    and the vector env agree (as SphereRoll's do).

    ``get_attr``, ``set_attr`` and ``env_method`` act on the vector env itself (the sub-envs
    are not separate objects): ``get_attr(name)`` returns ``[venv.name] * n`` for the
    requested indices, and ``set_attr`` and ``env_method`` accept only ``indices=None``.
    """

    def __init__(self, venv: gym.vector.VectorEnv):
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if isinstance(mode, str):
            mode = AutoresetMode(mode)
        if mode != AutoresetMode.NEXT_STEP:
            raise ValueError(
                f"venv.metadata['autoreset_mode'] must be AutoresetMode.NEXT_STEP, got {mode!r}"
            )
        self.venv = venv
        self.render_mode = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    # -- the VecEnv API ----------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seeds = self._seeds
        seed = None if all(s is None for s in seeds) else list(seeds)
        options = self._options[0] if self._options and self._options[0] else None
        if any(opt != self._options[0] for opt in self._options):
            raise ValueError("options must be the same for every sub-env of a vector env")
        obs, info = self.venv.reset(seed=seed, options=options)
        self.reset_infos = split_infos(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait called without step_async")
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        infos = split_infos(info, self.num_envs)
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if dones.any():
            obs = np.array(obs, copy=True)
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = obs[i].copy()
            obs[dones] = self._reset_done(dones)
        return obs, np.asarray(rewards, dtype=np.float32), dones, infos

    def _reset_done(self, dones: np.ndarray) -> np.ndarray:
        """Reset the sub-envs flagged in ``dones`` now; their first observations."""
        if dones.all():
            new_obs, info = self.venv.reset()
        else:
            try:
                new_obs, info = self.venv.reset(options={"reset_mask": dones.copy()})
            except (ValueError, TypeError, KeyError) as exc:
                raise RuntimeError(
                    "sub-envs finished at different steps and the vector env does not support "
                    "reset(options={'reset_mask': mask}); give all sub-envs the same episode "
                    f"length or add a partial reset to it ({exc})"
                ) from exc
        parts = split_infos(info, self.num_envs)
        for i in np.flatnonzero(dones):
            self.reset_infos[i] = parts[i]
        return np.asarray(new_obs)[dones]

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if indices is not None:
            raise ValueError("indices must be None: the sub-envs share one vector env object")
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        if indices is not None:
            raise ValueError("indices must be None: the sub-envs share one vector env object")
        return [getattr(self.venv, method_name)(*method_args, **method_kwargs)]

    def env_is_wrapped(self, wrapper_class, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self):
        return [None for _ in range(self.num_envs)]
