"""Distillation of a policy with state into an MLP or an LSTM actor, by DAgger.

DAgger (Ross, Gordon and Bagnell, 2011): the first round rolls the expert out; every later
round rolls the current student out, and the expert labels every observation the student
visits, with its own state carried along the student's trajectory. The student is refit on
all labels so far. With ``init_from`` (a shipped agent's file) the student starts as that
agent: the first round rolls it out, and every refit starts from its weights, with its frozen
observation normalization, so that DAgger refines an agent rather than building a new one.
The actor has the shipped agents' format, so that it loads with
:func:`agents.load_pretrained`: a memoryless MLP (:class:`agents.actors.PretrainedPolicy`,
PPO's clipped output, which fine-tunes with ``agents.train --init-from``), or an LSTM actor
in sb3-contrib RecurrentPPO's layout (:class:`agents.recurrent.RecurrentPolicy`), fit on
whole episodes so that it can learn what the expert keeps in its state.

The expert is any object with Stable-Baselines3's recurrent ``predict(observation, state,
episode_start)``; the library does not depend on which.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import sphere_env  # noqa: F401  (registers the ids)

from .recurrent import fit_recurrent_actor
from .shipped import FORMAT_VERSION, PretrainedPolicy, build_actor, load_policy

__all__ = ["DaggerConfig", "collect", "dagger", "fit_actor", "load_initial_student", "replay"]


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
    lstm_hidden: int = 0  # > 0: an LSTM actor of this width (agents.recurrent), 0: an MLP
    sequence_batch: int = 16  # episodes per gradient step of an LSTM actor
    epochs: int = 60
    batch_size: int = 512
    learning_rate: float = 1e-3
    seed: int = 0
    env_kwargs: dict = field(default_factory=dict)
    # a shipped agent's .pt file the student starts from (its sizes replace hidden and
    # lstm_hidden); None: a fresh student, the expert rolled out first
    init_from: str | None = None

    def __post_init__(self):
        for name in ("rounds", "episodes", "epochs", "batch_size", "sequence_batch"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not isinstance(self.lstm_hidden, int) or self.lstm_hidden < 0:
            raise ValueError(f"lstm_hidden must be an integer >= 0, got {self.lstm_hidden!r}")
        if not self.learning_rate > 0.0:
            raise ValueError(f"learning_rate must be in (0, inf), got {self.learning_rate!r}")


def collect(
    config: DaggerConfig,
    task,
    seeds: Sequence[int],
    expert,
    expert_view: Callable[[np.ndarray], np.ndarray],
    student: PretrainedPolicy | None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(observations, expert actions)`` of one episode per seed, run side by side.

    The student acts (the expert when ``student`` is None), its state carried along when it has
    memory; the expert sees ``expert_view(observation)`` and labels every step. Each episode
    ends at its own end: the steps of an env reset after it are not kept.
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
    state, student_state = None, None
    start = np.ones(len(seeds), dtype=bool)
    observations, labels, running = [], [], []
    done = np.zeros(len(seeds), dtype=bool)
    while not done.all():
        label, state = expert.predict(expert_view(obs), state, start)
        observations.append(obs.copy())
        labels.append(np.asarray(label, dtype=np.float32))
        running.append(~done)
        action = label
        if student is not None:
            action, student_state = student.predict(obs, student_state, start)
        start = np.zeros(len(seeds), dtype=bool)
        obs, _, terminated, truncated, _ = env.step(action)
        done |= terminated | truncated
    env.close()
    observations, labels, running = (np.stack(a, axis=1) for a in (observations, labels, running))
    return [(o[keep], a[keep]) for o, a, keep in zip(observations, labels, running, strict=True)]


def fit_actor(
    episodes: list[tuple[np.ndarray, np.ndarray]],
    config: DaggerConfig,
    norm: dict,
    init: PretrainedPolicy | None = None,
) -> PretrainedPolicy:
    """An actor fit to the expert's labels of ``episodes`` by mean squared error on the
    observations as it normalizes them (``norm``: frozen VecNormalize statistics): an MLP on
    single steps, or with ``config.lstm_hidden`` an LSTM actor on whole episodes. With
    ``init`` the fit starts from a copy of that agent's actor, of its sizes and algorithm."""
    obs_dim, act_dim = episodes[0][0].shape[1], episodes[0][1].shape[1]
    if init is not None:
        kept = {k: v for k, v in init.metadata.items() if k not in ("training", "evaluation")}
        metadata = {**copy.deepcopy(kept), "obs_norm": norm}
    else:
        metadata = {
            "format": FORMAT_VERSION,
            "algo": "recurrent_ppo" if config.lstm_hidden else "ppo",
            "env_id": config.env_id,
            "control_dt": config.control_dt,
            "obs_dim": int(obs_dim),
            "act_dim": int(act_dim),
            "hidden": list(config.hidden),
            "activation": "tanh",
            "squash": "clip",
            "obs_norm": norm,
        }
        if config.lstm_hidden:
            metadata["lstm_hidden"] = config.lstm_hidden
    if "lstm_hidden" in metadata:
        return fit_recurrent_actor(
            episodes,
            metadata,
            config.epochs,
            config.sequence_batch,
            config.learning_rate,
            config.seed,
            init_actor=None if init is None else init.actor,
        )
    torch.manual_seed(config.seed)
    if init is not None:
        actor = copy.deepcopy(init.actor)
    else:
        actor = build_actor(obs_dim, list(config.hidden), act_dim, "tanh")
    student = PretrainedPolicy(actor, metadata)
    observations = np.concatenate([obs for obs, _ in episodes])
    x = torch.as_tensor(student.normalize(observations), dtype=torch.float32)
    y = torch.as_tensor(np.concatenate([act for _, act in episodes]), dtype=torch.float32)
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


def replay(student: PretrainedPolicy, episodes: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The student's actions on the recorded observations of ``episodes``, each from its start
    (its state carried along when it has memory), concatenated."""
    length = max(len(obs) for obs, _ in episodes)
    padded = np.stack([np.pad(o, ((0, length - len(o)), (0, 0)), "edge") for o, _ in episodes])
    state, start, actions = None, np.ones(len(episodes), dtype=bool), []
    for t in range(length):
        action, state = student.predict(padded[:, t], state, start)
        start = np.zeros(len(episodes), dtype=bool)
        actions.append(action)
    actions = np.stack(actions, axis=1)
    return np.concatenate([a[: len(obs)] for a, (obs, _) in zip(actions, episodes, strict=True)])


def load_initial_student(config: DaggerConfig) -> PretrainedPolicy:
    """The agent of ``config.init_from``; ValueError unless it acts on ``config``'s env and
    control period."""
    path = Path(config.init_from)
    if path.suffix != ".pt" or not path.is_file() or not path.with_suffix(".json").is_file():
        raise ValueError(
            f"init_from must be a shipped-format agent, a .pt file with its .json beside it, "
            f"got {config.init_from!r}"
        )
    init = load_policy(path)
    if init.env_id != config.env_id or not np.isclose(init.control_dt, config.control_dt):
        raise ValueError(
            f"init_from must be an agent of {config.env_id} at control_dt={config.control_dt:g}, "
            f"got one of {init.env_id} at {init.control_dt:g} ({config.init_from})"
        )
    return init


def dagger(
    config: DaggerConfig,
    expert,
    expert_view: Callable[[np.ndarray], np.ndarray],
    log: Callable[[str], None] = print,
) -> tuple[PretrainedPolicy, list[dict]]:
    """Run DAgger; the student of the last round, and one record per round."""
    begin = time.perf_counter()
    seed = config.first_seed
    episodes, history = [], []
    student, norm, init = None, None, None
    if config.init_from is not None:
        init = load_initial_student(config)
        student, norm = init, init.metadata["obs_norm"]
    for round_index in range(config.rounds):
        for task in config.tasks:
            seeds = range(seed, seed + config.episodes)
            seed += config.episodes
            episodes += collect(config, task, seeds, expert, expert_view, student)
        if norm is None:  # frozen after the expert's round, as a trained agent's VecNormalize
            observations = np.concatenate([obs for obs, _ in episodes])
            norm = {
                "mean": observations.mean(axis=0).tolist(),
                "var": observations.var(axis=0).tolist(),
                "epsilon": 1e-8,
                "clip_obs": 10.0,
            }
        student = fit_actor(episodes, config, norm, init)
        labels = np.concatenate([act for _, act in episodes])
        record = {
            "round": round_index,
            "samples": int(len(labels)),
            "label_rms": float(np.sqrt(np.mean((replay(student, episodes) - labels) ** 2))),
            "next_seed": seed,
            "wall_time_s": round(time.perf_counter() - begin, 1),
        }
        history.append(record)
        log(
            f"round {round_index}: {record['samples']} samples, action RMS "
            f"{record['label_rms']:.3f}, {record['wall_time_s']:.0f} s"
        )
    return student, history
