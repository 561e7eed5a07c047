"""Distillation of a policy with state into a memoryless MLP actor, by DAgger.

DAgger (Ross, Gordon and Bagnell, 2011): the first round rolls the expert out; every later
round rolls the current student out, and the expert labels every observation the student
visits, with its own state carried along the student's trajectory. The student is refit on
all labels so far. The actor has the shipped agents' format
(:class:`agents.shipped.PretrainedPolicy`, PPO's clipped output), so that it loads with
:func:`agents.load_pretrained` and fine-tunes with ``agents.train --init-from``.

The expert is any object with Stable-Baselines3's recurrent ``predict(observation, state,
episode_start)``; the library does not depend on which.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import sphere_env  # noqa: F401  (registers the ids)

from .shipped import FORMAT_VERSION, PretrainedPolicy, build_actor

__all__ = ["DaggerConfig", "collect", "dagger", "fit_actor"]


@dataclass
class DaggerConfig:
    """Settings of a DAgger run; ``tasks`` are task names or trajectories of the env."""

    env_id: str = "SphereRoll3D-v2"
    control_dt: float = 0.1
    tasks: Sequence[Any] = ("step", "line", "circle")
    rounds: int = 6
    episodes: int = 32  # per task and round
    first_seed: int = 10_000  # env reset seeds first_seed, first_seed + 1, ...: not 0-9
    hidden: Sequence[int] = (64, 64)
    epochs: int = 60
    batch_size: int = 512
    learning_rate: float = 1e-3
    seed: int = 0
    env_kwargs: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("rounds", "episodes", "epochs", "batch_size"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not self.learning_rate > 0.0:
            raise ValueError(f"learning_rate must be in (0, inf), got {self.learning_rate!r}")


def collect(
    config: DaggerConfig,
    task,
    seeds: Sequence[int],
    expert,
    expert_view: Callable[[np.ndarray], np.ndarray],
    student: PretrainedPolicy | None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(observations, expert actions)`` of one episode per seed, all at once.

    The student acts (the expert when ``student`` is None); the expert sees
    ``expert_view(observation)`` and labels every step.
    """
    options = {} if isinstance(task, str) else {"trajectory": task}
    name = task if isinstance(task, str) else "step"
    env = gym.make_vec(
        config.env_id,
        num_envs=len(seeds),
        task=name,
        control_dt=config.control_dt,
        **config.env_kwargs,
    )
    obs, _ = env.reset(seed=[int(s) for s in seeds], options=options)
    state, start = None, np.ones(len(seeds), dtype=bool)
    observations, labels = [], []
    done = np.zeros(len(seeds), dtype=bool)
    while not done.all():
        label, state = expert.predict(expert_view(obs), state, start)
        start[:] = False
        observations.append(obs.copy())
        labels.append(np.asarray(label, dtype=np.float32))
        action = label if student is None else student.predict(obs)[0]
        obs, _, terminated, truncated, _ = env.step(action)
        done |= terminated | truncated
    env.close()
    return np.concatenate(observations), np.concatenate(labels)


def fit_actor(
    observations: np.ndarray, labels: np.ndarray, config: DaggerConfig, norm: dict
) -> PretrainedPolicy:
    """A fresh actor fit to ``labels`` by mean squared error on the observations as it
    normalizes them (``norm``: frozen VecNormalize statistics)."""
    torch.manual_seed(config.seed)
    actor = build_actor(observations.shape[1], list(config.hidden), labels.shape[1], "tanh")
    student = PretrainedPolicy(
        actor,
        {
            "format": FORMAT_VERSION,
            "algo": "ppo",
            "env_id": config.env_id,
            "control_dt": config.control_dt,
            "obs_dim": int(observations.shape[1]),
            "act_dim": int(labels.shape[1]),
            "hidden": list(config.hidden),
            "activation": "tanh",
            "squash": "clip",
            "obs_norm": norm,
        },
    )
    x = torch.as_tensor(student.normalize(observations), dtype=torch.float32)
    y = torch.as_tensor(labels, dtype=torch.float32)
    optimizer = torch.optim.Adam(actor.parameters(), lr=config.learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, config.epochs)
    generator = torch.Generator().manual_seed(config.seed)
    for _ in range(config.epochs):
        order = torch.randperm(len(x), generator=generator)
        for batch in order.split(config.batch_size):
            loss = torch.mean((actor(x[batch]) - y[batch]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        schedule.step()
    return student


def dagger(
    config: DaggerConfig,
    expert,
    expert_view: Callable[[np.ndarray], np.ndarray],
    log: Callable[[str], None] = print,
) -> tuple[PretrainedPolicy, list[dict]]:
    """Run DAgger; the student of the last round, and one record per round."""
    begin = time.perf_counter()
    seed = config.first_seed
    data_obs, data_act, history = [], [], []
    student, norm = None, None
    for round_index in range(config.rounds):
        for task in config.tasks:
            seeds = range(seed, seed + config.episodes)
            seed += config.episodes
            obs, act = collect(config, task, seeds, expert, expert_view, student)
            data_obs.append(obs)
            data_act.append(act)
        observations, labels = np.concatenate(data_obs), np.concatenate(data_act)
        if norm is None:  # frozen after the expert's round, as a trained agent's VecNormalize
            norm = {
                "mean": observations.mean(axis=0).tolist(),
                "var": observations.var(axis=0).tolist(),
                "epsilon": 1e-8,
                "clip_obs": 10.0,
            }
        student = fit_actor(observations, labels, config, norm)
        fit = student.predict(observations)[0]
        record = {
            "round": round_index,
            "samples": int(len(observations)),
            "label_rms": float(np.sqrt(np.mean((fit - labels) ** 2))),
            "next_seed": seed,
            "wall_time_s": round(time.perf_counter() - begin, 1),
        }
        history.append(record)
        log(
            f"round {round_index}: {record['samples']} samples, action RMS "
            f"{record['label_rms']:.3f}, {record['wall_time_s']:.0f} s"
        )
    return student, history
