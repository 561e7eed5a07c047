"""Shipped agents with memory: an LSTM actor in the layout of sb3-contrib's ``RecurrentPPO``.

The actor is RecurrentPPO's ``MlpLstmPolicy`` actor without its noise: the normalized
observation goes through one LSTM layer, its output through an MLP to the action, clipped to
[-1, 1]. ``predict`` follows sb3-contrib's recurrent protocol: it takes and returns the LSTM
state ``(h, c)``, each of shape ``(1, n, lstm_hidden)``, and zeroes it where
``episode_start`` is true (or when ``state`` is None).

Stored as the memoryless agents are (:mod:`agents.shipped`): the weights' ``state_dict`` in
``<stem>.pt`` and the JSON metadata beside it, which names ``lstm_hidden``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from torch import nn

from .actors import PretrainedPolicy, build_actor

__all__ = ["RecurrentActor", "RecurrentPolicy", "fit_recurrent_actor"]


class RecurrentActor(nn.Module):
    """``LSTM(obs_dim -> lstm_hidden)`` followed by an MLP head to the action."""

    def __init__(
        self, obs_dim: int, lstm_hidden: int, hidden: list[int], act_dim: int, activation: str
    ):
        super().__init__()
        self.lstm = nn.LSTM(obs_dim, lstm_hidden)
        self.head = build_actor(lstm_hidden, hidden, act_dim, activation)

    @classmethod
    def from_metadata(cls, meta: dict[str, Any]) -> RecurrentActor:
        """A fresh actor of the sizes a recurrent agent's metadata names."""
        sizes = (meta["obs_dim"], meta["lstm_hidden"], list(meta["hidden"]), meta["act_dim"])
        return cls(*sizes, meta["activation"])

    def forward(self, sequence: torch.Tensor, state=None) -> tuple[torch.Tensor, tuple]:
        """Pre-clip actions of ``sequence`` (T, n, obs_dim) from ``state`` (zeros when None)."""
        latent, state = self.lstm(sequence, state)
        return self.head(latent), state


class RecurrentPolicy(PretrainedPolicy):
    """A deterministic LSTM actor with sb3-contrib's recurrent ``predict``.

    Parameters
    ----------
    actor : RecurrentActor
        Maps normalized observation sequences to pre-clip actions.
    metadata : dict
        As :class:`agents.actors.PretrainedPolicy`'s, with ``lstm_hidden``.
    """

    def __init__(self, actor: RecurrentActor, metadata: dict[str, Any]):
        super().__init__(actor, metadata)
        if metadata["squash"] != "clip":
            raise ValueError(f"squash must be 'clip' (an LSTM actor), got {metadata['squash']!r}")
        self.lstm_hidden = int(metadata["lstm_hidden"])

    def __repr__(self) -> str:
        return (
            f"RecurrentPolicy(algo={self.algo!r}, env_id={self.env_id!r}, "
            f"control_dt={self.control_dt}, lstm_hidden={self.lstm_hidden})"
        )

    def initial_state(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The zero LSTM state of ``n`` episodes."""
        zeros = np.zeros((1, n, self.lstm_hidden), dtype=np.float32)
        return zeros, zeros.copy()

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Action and next LSTM state for one observation ``(obs_dim,)`` or a batch.

        ``state`` is the ``(h, c)`` this method returned for the previous step (None at the
        start); ``episode_start`` (bool, one per observation) zeroes the state of the
        episodes that begin here. Returns ``(action, state)``.
        """
        batch, single = self.checked_batch(observation, deterministic)
        n = len(batch)
        h, c = self.initial_state(n) if state is None else (np.array(s, np.float32) for s in state)
        if h.shape != (1, n, self.lstm_hidden) or c.shape != h.shape:
            raise ValueError(
                f"state must be two arrays of shape (1, {n}, {self.lstm_hidden}), "
                f"got {h.shape} and {c.shape}"
            )
        if episode_start is not None:
            keep = 1.0 - np.asarray(episode_start, dtype=np.float32).reshape(1, n, 1)
            h, c = h * keep, c * keep
        with torch.no_grad():
            out, (h_next, c_next) = self.actor(
                torch.as_tensor(batch[None], dtype=torch.float32),
                (torch.as_tensor(h), torch.as_tensor(c)),
            )
        action = self.squashed(out[0].numpy())
        return (action[0] if single else action), (h_next.numpy(), c_next.numpy())

    __call__ = predict


def fit_recurrent_actor(
    episodes: list[tuple[np.ndarray, np.ndarray]],
    metadata: dict[str, Any],
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int,
    init_actor: RecurrentActor | None = None,
) -> RecurrentPolicy:
    """An LSTM actor fit to the labels of whole ``episodes``, ``(observations, labels)``
    each, by mean squared error through time from the zero state (``metadata``: the new
    policy's, ``lstm_hidden``, ``hidden`` and ``obs_norm`` included); ``batch_size`` counts
    episodes. The fit starts from a copy of ``init_actor`` if given (of ``metadata``'s sizes),
    else from a fresh actor."""
    torch.manual_seed(seed)
    if init_actor is not None:
        actor = copy.deepcopy(init_actor)
    else:
        actor = RecurrentActor.from_metadata(metadata)
    policy = RecurrentPolicy(actor, metadata)
    length = max(len(obs) for obs, _ in episodes)
    x = np.zeros((length, len(episodes), metadata["obs_dim"]), dtype=np.float32)
    y = np.zeros((length, len(episodes), metadata["act_dim"]), dtype=np.float32)
    mask = np.zeros((length, len(episodes), 1), dtype=np.float32)
    for k, (obs, labels) in enumerate(episodes):  # padded at the end, masked out of the loss
        x[: len(obs), k] = policy.normalize(obs)
        y[: len(obs), k] = labels
        mask[: len(obs), k] = 1.0
    x, y, mask = (torch.as_tensor(a) for a in (x, y, mask))
    actor.train()
    optimizer = torch.optim.Adam(actor.parameters(), lr=learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, epochs)
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for batch in torch.randperm(len(episodes), generator=generator).split(batch_size):
            out, _ = actor(x[:, batch])
            weight = mask[:, batch]
            loss = torch.sum(weight * (out - y[:, batch]) ** 2) / (weight.sum() * y.shape[-1])
            optimizer.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(actor.parameters(), 1.0)  # LSTMs through 100+ steps
            optimizer.step()
        schedule.step()
    actor.eval()
    return policy
