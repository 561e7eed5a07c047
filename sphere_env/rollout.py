"""The episode runner: one policy, one or a batch of episodes, every step recorded.

- :func:`rollout`: one episode in a single env (sample and hold, extra ``info`` entries and
  env attributes on request);
- :func:`rollout_vector`: one episode per seed, all at once in an env id's native vector env,
  each run to its own end.

Both call the policy with Stable-Baselines3's protocol,
``predict(obs, state=state, episode_start=start, deterministic=True)``, passing the state back
(policies with memory, such as :class:`baselines.PathFollower3D`); a plain callable
``obs -> action`` works too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from sphere_env.checks import integer

__all__ = ["rollout", "rollout_vector"]


def _act(policy, obs, state, start):
    """One call of ``policy`` (SB3's protocol, or a plain callable): ``(action, state)``."""
    if hasattr(policy, "predict"):
        return policy.predict(obs, state=state, episode_start=start, deterministic=True)
    return policy(obs), None


def rollout(
    env,
    policy,
    seed: int | None = None,
    options: dict | None = None,
    hold: int = 1,
    max_steps: int | None = None,
    info_keys: Sequence[str] = (),
    attributes: Sequence[str] = (),
) -> dict:
    """Run ``policy`` on a single SphereRoll env for one episode and record it.

    Parameters
    ----------
    env : gymnasium.Env
        A ``SphereRoll`` env (``gym.make`` or the class); wrappers are fine.
    policy : object with ``predict(obs) -> (action, state)`` or a callable ``obs -> action``
        One with a ``control_dt`` attribute (LQR, MPC, shipped agents) must have been made
        for the env's ``control_dt`` x ``hold``, else ``ValueError``.
    seed, options : passed to ``env.reset``.
    hold : int
        Query the policy every ``hold`` env steps and hold its action in between (sample and
        hold). With the env at a fine ``control_dt`` this simulates a slower controller while
        recording the motion between its samples; ``hold=1`` is the plain loop.
    max_steps : int, optional
        Stop after this many env steps even if the episode goes on.
    info_keys : sequence of str
        Further ``info`` entries to record at every state (e.g. the 3D env's ``"axle_tilt"``).
    attributes : sequence of str
        Attributes of ``env.unwrapped`` to record at every state (a method is called), e.g.
        ``"state"``.

    Returns
    -------
    dict of ndarrays
        ``time`` (T+1,), ``position``, ``reference`` (T+1, 2), ``tracking_error`` (T+1,),
        ``q``, ``qd`` (T+1, 4), ``observation`` (T+1, 14) and each of ``info_keys`` and
        ``attributes`` at the states ``t_0 .. t_T``; ``action``, ``torque`` (T, 2) and
        ``reward`` (T,) over the intervals ``[t_k, t_k+1)``; ``dt`` (the env's control
        period), ``terminated``, ``truncated``, ``nonfinite`` (bools, as 0-d arrays) and
        ``max_torque``.
    """
    hold = integer(hold, "hold")
    base = env.unwrapped
    designed = getattr(policy, "control_dt", None)
    period = getattr(base, "control_dt", None)
    if (
        designed is not None
        and period is not None
        and not math.isclose(designed, period * hold, rel_tol=1e-9)
    ):
        raise ValueError(
            f"policy control_dt ({designed:g} s) must be the env's control_dt x hold "
            f"({period:g} s x {hold} = {period * hold:g} s): the policy was made for another "
            "control period"
        )
    keys = ("time", "position", "reference", "tracking_error", "q", "qd", *info_keys)

    def attribute(name):
        value = getattr(base, name)
        return value() if callable(value) else value

    obs, info = env.reset(seed=seed, options=options)
    rec = {k: [info[k]] for k in keys}
    rec.update({name: [attribute(name)] for name in attributes})
    rec["observation"] = [obs]
    actions, torques, rewards = [], [], []
    terminated = truncated = False
    nonfinite = bool(info.get("nonfinite", False))
    steps = 0
    action = state = None
    while not (terminated or truncated) and (max_steps is None or steps < max_steps):
        if steps % hold == 0:
            action, state = _act(policy, obs, state, np.array([steps == 0]))
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        for k in keys:
            rec[k].append(info[k])
        for name in attributes:
            rec[name].append(attribute(name))
        rec["observation"].append(obs)
        actions.append(np.asarray(action, dtype=float))
        torques.append(info["torque"])
        rewards.append(reward)
        nonfinite = nonfinite or bool(info.get("nonfinite", False))
    out = {k: np.asarray(v, dtype=float) for k, v in rec.items()}
    out["action"] = np.asarray(actions, dtype=float).reshape(-1, 2)
    out["torque"] = np.asarray(torques, dtype=float).reshape(-1, 2)
    out["reward"] = np.asarray(rewards, dtype=float)
    out["dt"] = float(base.control_dt)
    out["max_torque"] = float(base.params.max_torque)
    out["terminated"] = np.asarray(terminated)
    out["truncated"] = np.asarray(truncated)
    out["nonfinite"] = np.asarray(nonfinite)
    return out


def rollout_vector(
    env_id: str,
    seeds: Sequence[int],
    policy,
    control_dt: float,
    info_keys: Sequence[str] = (),
    **env_kwargs,
) -> list[dict]:
    """One episode per seed, all at once in ``env_id``'s native vector env.

    Parameters
    ----------
    env_id : str
        A registered id with a vector entry point (``gym.make_vec``).
    seeds : sequence of int
        The reset seed of each episode (one sub-env each).
    policy : object with a batched ``predict``
        Called on the whole batch at every step; sub-envs whose episode has ended keep
        stepping (their records stop at their own end).
    control_dt : float
        The env's control period (s).
    info_keys : sequence of str
        Further ``info`` entries to record per state (reset included).
    **env_kwargs
        Passed to ``gym.make_vec`` with ``control_dt`` (``task``, ``params``, ...).

    Returns
    -------
    list of dict
        Per episode: ``position``, ``reference`` (T+1, 2), ``torque`` (T, 2), ``dt``,
        ``nonfinite``, each of ``info_keys`` (T+1, ...) and, from the 3D env,
        ``mujoco_warnings`` (the count of MuJoCo's instability warnings).
    """
    venv = gym.make_vec(env_id, num_envs=len(seeds), control_dt=control_dt, **env_kwargs)
    obs, info = venv.reset(seed=[int(s) for s in seeds])
    n = len(seeds)
    pos, ref, torque = [info["position"]], [info["reference"]], []
    extra = {key: [info[key]] for key in info_keys}
    nonfinite = np.array(info["nonfinite"], dtype=bool)
    warnings = np.asarray(info.get("mujoco_warnings", np.zeros(n)), dtype=float)
    length = np.zeros(n, dtype=int)  # steps of each episode (they may end at different steps)
    done = np.zeros(n, dtype=bool)
    state, start = None, np.ones(n, dtype=bool)
    while not done.all():
        action, state = _act(policy, obs, state, start)
        start = np.zeros(n, dtype=bool)
        obs, _, terminated, truncated, info = venv.step(action)
        live = ~done
        pos.append(info["position"])
        ref.append(info["reference"])
        torque.append(info["torque"])
        for key in info_keys:
            extra[key].append(info[key])
        nonfinite |= live & np.asarray(info["nonfinite"], dtype=bool)
        if "mujoco_warnings" in info:
            warnings = np.where(live, info["mujoco_warnings"], warnings)
        length += live
        done |= np.asarray(terminated | truncated, dtype=bool)
    venv.close()
    pos, ref, torque = np.array(pos), np.array(ref), np.array(torque)
    out = []
    for i in range(n):
        k = length[i]
        rec = {
            "position": pos[: k + 1, i],
            "reference": ref[: k + 1, i],
            "torque": torque[:k, i],
            "dt": control_dt,
            "nonfinite": bool(nonfinite[i]),
            **{key: np.asarray(values)[: k + 1, i] for key, values in extra.items()},
        }
        if "mujoco_warnings" in info:  # the 3D env counts them instead of printing them
            rec["mujoco_warnings"] = int(warnings[i])
        out.append(rec)
    return out
