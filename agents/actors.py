"""The actors of shipped agents: an MLP with SB3-style ``predict``.

:class:`PretrainedPolicy` maps a normalized observation through an MLP; PPO's action is its
output clipped to [-1, 1] (as SB3's ``predict`` clips), SAC's is its ``tanh``. The files it is
stored in, and the agents shipped, are :mod:`agents.shipped`'s; the actor with memory is
:mod:`agents.recurrent`'s.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from . import algos
from .hyperparameters import action_curve, mapped_action

__all__ = ["PretrainedPolicy", "build_actor"]


def build_actor(obs_dim: int, hidden: list[int], act_dim: int, activation: str) -> nn.Sequential:
    """``Linear, act, ..., Linear`` with the given hidden sizes."""
    act = algos.activation(activation)
    layers: list[nn.Module] = []
    size = obs_dim
    for width in hidden:
        layers += [nn.Linear(size, width), act()]
        size = width
    layers.append(nn.Linear(size, act_dim))
    return nn.Sequential(*layers)


class PretrainedPolicy:
    """A deterministic actor with SB3-style ``predict``.

    Parameters
    ----------
    actor : torch.nn.Sequential
        Maps normalized observations to pre-squash actions.
    metadata : dict
        The JSON metadata (``algo``, ``env_id``, ``control_dt``, ``squash``, ``obs_norm``, ...).
    """

    def __init__(self, actor: nn.Sequential, metadata: dict[str, Any]):
        self.actor = actor.eval()
        self.metadata = metadata
        self.algo = metadata["algo"]
        self.env_id = metadata["env_id"]
        self.control_dt = float(metadata["control_dt"])
        if metadata["squash"] not in ("clip", "tanh"):
            raise ValueError(f"squash must be 'clip' or 'tanh', got {metadata['squash']!r}")
        self.squash = metadata["squash"]
        norm = metadata.get("obs_norm")
        if norm is None:
            self._mean = self._scale = None
        else:
            self._mean = np.asarray(norm["mean"], dtype=np.float64)
            self._scale = np.sqrt(np.asarray(norm["var"], dtype=np.float64) + norm["epsilon"])
            self._clip = float(norm["clip_obs"])
        self.obs_dim = int(metadata["obs_dim"])
        # agents trained with agents.train's action_scale and action_curve map their action
        # as in training (default: scale 1, linear: the action as it is)
        self.action_scale = float(metadata.get("action_scale", 1.0))
        self.action_curve = action_curve(metadata)

    def __repr__(self) -> str:
        return (
            f"PretrainedPolicy(algo={self.algo!r}, env_id={self.env_id!r}, "
            f"control_dt={self.control_dt})"
        )

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """Observation as the network sees it (VecNormalize's transform, frozen)."""
        obs = np.asarray(observation, dtype=np.float32)
        if self._mean is None:
            return obs
        return np.clip((obs - self._mean) / self._scale, -self._clip, self._clip)

    def checked_batch(self, observation, deterministic: bool) -> tuple[np.ndarray, bool]:
        """``(normalized batch (n, obs_dim), whether one observation came)``; ``ValueError``
        for a wrong shape or ``deterministic=False``."""
        if not deterministic:
            raise ValueError("deterministic must be True: shipped agents keep only the mean action")
        obs = np.asarray(observation)
        if obs.shape[-1:] != (self.obs_dim,) or obs.ndim not in (1, 2):
            raise ValueError(
                f"observation must have shape ({self.obs_dim},) or (n, {self.obs_dim}), "
                f"got {obs.shape}"
            )
        return self.normalize(obs.reshape(-1, self.obs_dim)), obs.ndim == 1

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Action for one observation ``(obs_dim,)`` or a batch ``(n, obs_dim)``.

        Returns ``(action, None)`` like SB3. Shipped agents are deterministic:
        ``deterministic=False`` raises ``ValueError``.
        """
        batch, single = self.checked_batch(observation, deterministic)
        with torch.no_grad():
            out = self.actor(torch.as_tensor(batch, dtype=torch.float32)).numpy()
        action = self.squashed(out)
        return (action[0] if single else action), None

    def squashed(self, out: np.ndarray) -> np.ndarray:
        """The action of the actor's pre-squash output: clipped or ``tanh``, then mapped by
        ``action_scale`` and ``action_curve``."""
        action = np.tanh(out) if self.squash == "tanh" else np.clip(out, -1.0, 1.0)
        if self.action_scale != 1.0:
            action = mapped_action(action, self.action_scale, self.action_curve)
        return action

    __call__ = predict
