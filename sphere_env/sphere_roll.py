"""SphereRoll: the decoupled spherical rolling robot of Kayacan et al. as a Gymnasium env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _kernels as kn
from .config import ConfiguredEnv, EnvConfig, check_render_mode
from .dynamics import check_model, model_constants
from .episode import check_action, noisy_observation, randomized_plant, reset_episode
from .observation_reward import OBS_HIGH, Obs
from .rendering import RendererOwner
from .trajectories import evaluate, path_positions

__all__ = ["SphereRollEnv", "Obs"]


class SphereRollEnv(ConfiguredEnv, RendererOwner, gym.Env):
    r"""A spherical rolling robot driven by a 2-DOF pendulum, tracking a path on the ground.

    ## Description

    The robot of Kayacan, Bayraktaroglu and Saeys, "Modeling and Control of a Spherical
    Rolling Robot: A Decoupled Dynamics Approach": a spherical shell (mass 3 kg, radius 0.2 m)
    with a pendulum (2 kg, 0.075 m) hung at its centre on two motor axes. Following the paper's
    decoupled dynamics (eqs. 29-32), rolling about the shell's x axis, coordinates
    ``(theta, alpha)`` and torque ``tau_x``, moves the robot along the ground's y axis, and
    rolling about the y axis, ``(phi, beta)`` with ``tau_y``, moves it along x. ``alpha`` and
    ``beta`` are measured relative to the shell, so ``alpha - theta`` and ``beta - phi`` are the
    pendulums' angles from the downward vertical. The task is to follow a reference path.

    Two models (``model=``, see ``sphere_env.dynamics``):

    - ``"paper"`` (SphereRoll-v0): eqs. (31)-(32) with input forces (26)/(28) as printed, only
      the misprint in ``V11`` corrected; ground position ``x = R phi, y = -R theta``.
    - ``"rolling"`` (SphereRoll-v1): the model consistent with rolling without slip and with a
      motor acting between shell and pendulum (``Q = (0, tau)``); ``x = -R phi, y = R theta``.

    Integration is classical RK4 at ``physics_dt`` under a zero-order hold of the torque over
    ``control_dt`` (a whole number of physics steps).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``(tau_x, tau_y) / max_torque``. Values outside [-1, 1]
    saturate at the bound (the paper's 2.5 N m saturation). A non-finite action or one of the
    wrong shape raises ``ValueError`` and leaves the env as it was.

    ## Observation Space

    ``Box(-high, high, (14,), float32)``, ground frame (x, y), SI units; every entry is
    clipped to its bound. Named indices in :class:`Obs`.

    | Index | Observation                                   | Unit     | Bound |
    |-------|-----------------------------------------------|----------|-------|
    | 0, 1  | position error, reference - position (x, y)   | m        | 10    |
    | 2, 3  | velocity error, reference - velocity (x, y)   | m/s      | 10    |
    | 4, 5  | reference acceleration (x, y), feed-forward   | m/s^2    | 10    |
    | 6, 7  | sphere centre velocity (x, y)                 | m/s      | 10    |
    | 8, 9  | sin, cos of ``alpha - theta`` (tau_x's pendulum) | -     | 1     |
    | 10, 11| sin, cos of ``beta - phi`` (tau_y's pendulum) | -        | 1     |
    | 12    | d(alpha - theta)/dt / 10                      | 10 rad/s | 10    |
    | 13    | d(beta - phi)/dt / 10                         | 10 rad/s | 10    |

    With ``observation_noise > 0`` Gaussian noise of that standard deviation (in these units)
    is added to every entry before clipping.

    ## Rewards

    ``r = -control_dt * (error_weight * |p_ref - p| + effort_weight * |a|^2)`` after each step,
    with ``|p_ref - p|`` the tracking error in m and ``a`` the saturated normalized action. An
    episode's return therefore approximates minus the time integral of error plus effort and is
    comparable across control periods. Defaults ``error_weight=1``, ``effort_weight=0.01``.

    ## Starting State

    At rest, both pendulums hanging down, at the path's start: ``initial_position`` of a
    built-in path (the origin for random tasks), else the reference position at t = 0.
    ``reset(options={"initial_state": s})`` sets
    ``s = (theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)`` instead, and
    ``reset(options={"trajectory": traj})`` sets the path of that episode only.

    Tasks (``task=``), drawn anew at every reset from ``self.np_random``, all starting at the
    origin:

    - ``"step"``: hold a target at a distance uniform in [0.1, 0.5] m, direction uniform
      (the paper's step response);
    - ``"line"``: a straight line at a speed uniform in [0.05, 0.3] m/s, direction uniform;
    - ``"circle"``: radius uniform in [0.5, 1.5] m, period uniform in [15, 30] s, either way
      round (the paper's curvilinear path is radius 1 m, period 20 s).

    Or a path: ``trajectories.Step``, ``Line``, ``Circle`` or any callable
    ``traj(t) -> (position, velocity, acceleration)``.

    ## Episode End

    Truncated after ``episode_time`` s (rounded up to whole control steps); defaults 10 s for
    ``"step"``, ``"line"`` and custom paths, 20 s for ``"circle"`` and ``Circle``. Terminated
    only if the integration blows up: a non-finite state, or one beyond the physical bounds
    (``dynamics.MAX_POSITION`` = 1e3 m from the origin, ``dynamics.MAX_RATE`` = 1e4 rad/s).
    The state is then kept at its last good value and ``info["nonfinite"]`` is True. No NaN or
    inf reaches the caller.

    ``info`` on reset and every step: ``time`` (s), ``q`` (4), ``qd`` (4), ``position`` (2, m),
    ``reference`` (2, m), ``tracking_error`` (m), ``torque`` (2, the motor torque applied after
    saturation, N m), ``nonfinite`` (bool).

    ## Arguments

    ``gym.make("SphereRoll-v0", task="step", control_dt=0.01, physics_dt=0.001,
    episode_time=None, params=None, render_mode=None)``

    - ``task``: ``"step"``, ``"line"``, ``"circle"`` or a path (see above).
    - ``control_dt``, ``physics_dt``: s; ``control_dt`` a whole multiple of ``physics_dt``.
    - ``episode_time``: s, or ``None`` for the task's default.
    - ``params``: a :class:`SphereParams` or a dict of its fields (the plant's parameters).
    - ``model``: ``"paper"`` or ``"rolling"`` (set by the id).
    - ``error_weight``, ``effort_weight``: reward weights, >= 0.
    - ``disturbance_torque``: constant torque (N m) added to the motor torques, for
      robustness studies; default (0, 0).
    - ``observation_noise``: standard deviation of Gaussian observation noise; default 0.
    - ``render_mode``: ``"human"`` or ``"rgb_array"``.

    All arguments are keywords. Those other than ``model`` and ``render_mode`` are the fields of
    :class:`sphere_env.config.EnvConfig`, which checks them (``env.config``; each is also an
    attribute of the env, e.g. ``env.control_dt``); an unknown one raises ``ValueError``.

    ## Version History

    - v1: the corrected model (``model="rolling"``). The printed model contradicts rolling
      without slip (eq. 6 gives the centre's velocity the wrong sign, which flips every
      ``m_p R l`` term of M and V) and applies the motor torque to both coordinates
      (eqs. 26, 28), which only fits an absolute pendulum angle. v1 fixes both; a full 3D MuJoCo
      simulation agrees with it on straight-line driving. Its pendulum dynamics are unstable
      under a fixed shell (non-minimum phase), so the paper's controller fails on it.
    - v0: the paper's model as printed (only the ``V11`` misprint corrected), to reproduce it.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(self, *, model: str = "paper", render_mode: str | None = None, **kwargs: Any):
        self.model = check_model(model)
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.control_dt))}

        self._k = model_constants(self.params, self.model)
        self._consts = kn.kernel_constants(self._k, self.config)[None, :]  # one row per env
        self._drawn: dict[str, float] = {}
        self.observation_space = spaces.Box(-OBS_HIGH, OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

        self._rows, self._flags = kn.buffers(1)  # a batch of one for the kernels
        self._row = self._rows[0]
        self._action = np.zeros((1, 2))
        self._steps = 0
        self.trajectory = None
        self._renderer = None
        self._history: list = []
        self._planned = None

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        traj, state, path_params, custom = reset_episode(
            self.task, options, self.np_random, self._k
        )
        # Everything validated: only now change the env.
        if self.randomize:
            self._consts[0], self._drawn = randomized_plant(self.config, self.model, self.np_random)
        self.trajectory = traj
        row = self._row
        row[kn.STATE] = state
        row[kn.PATH] = path_params
        row[kn.TORQUE] = 0.0
        row[kn.T_NEXT] = 0.0
        self._flags[0, kn.CUSTOM] = custom
        self._steps = 0
        if custom:
            row[kn.REF] = evaluate(traj, 0.0)
        kn.observe(self._rows, self._flags, self._flags[:, kn.ACTIVE], self._consts)
        self._history = []
        self._planned = None
        self._record()
        return self._observation(), self._info(True)

    def step(self, action):
        act = check_action(action, self.trajectory is not None)
        self._action[0] = act
        t_next = (self._steps + 1) * self.control_dt
        row = self._row
        if self._flags[0, kn.CUSTOM]:
            row[kn.REF] = evaluate(self.trajectory, t_next)
        row[kn.T_NEXT] = t_next
        bad = kn.step_serial(self._rows, self._flags, self._action, self._consts)
        if bad >= 0:
            raise ValueError(f"action must be finite, got {act.tolist()}")
        self._steps += 1
        finite = self._flags[0, kn.FINITE]
        truncated = self._steps >= self.max_steps
        self._record()
        return (
            self._observation(),
            float(row[kn.REWARD]),
            not finite,
            truncated,
            self._info(finite),
        )

    def _record(self) -> None:
        if self.render_mode is not None:
            self._history.append((self._row[kn.POSITION].copy(), self._row[kn.REF][:2].copy()))
        if self.render_mode == "human":
            self.render()

    def _observation(self) -> np.ndarray:
        return noisy_observation(self._row[kn.OBS], self.observation_noise, self.np_random)

    def _info(self, finite) -> dict[str, Any]:
        row = self._row
        return {
            "time": self._steps * self.control_dt,
            "q": row[0:4].copy(),
            "qd": row[4:8].copy(),
            "position": row[kn.POSITION].copy(),
            "reference": row[kn.REF][:2].copy(),
            "tracking_error": float(row[kn.ERROR]),
            "torque": row[kn.TORQUE].copy(),
            "nonfinite": not finite,
            **{f"param_{name}": value for name, value in self._drawn.items()},
        }

    # -- extras --------------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """A copy of ``(theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)``."""
        return self._row[kn.STATE].copy()

    @property
    def time(self) -> float:
        return self._steps * self.control_dt

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without render_mode; pass render_mode='rgb_array' or 'human'."
            )
            return None
        if self._renderer is None:
            from .rendering import TopViewRenderer

            self._renderer = TopViewRenderer(self.render_mode, self.metadata["render_fps"])
        if self._planned is None:  # the reference over the whole episode fixes the view
            self._planned = path_positions(self.trajectory, self.max_steps * self.control_dt, 400)
        state = self._row[kn.STATE]
        return self._renderer.draw(
            self._history,
            pendulum_angles=(state[1] - state[0], state[3] - state[2]),
            time=self.time,
            radius=self.params.radius,
            planned=self._planned,
        )

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._row = self._rows[0]  # keep the row a view of the unpickled batch
