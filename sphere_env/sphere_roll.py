"""SphereRoll: the decoupled spherical rolling robot of Kayacan et al. as a Gymnasium env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _config, _kernels
from .dynamics import K_GX, K_GY, K_R, check_model, model_constants
from .params import SphereParams
from .trajectories import Trajectory, as_trajectory, evaluate, sample_task

__all__ = ["SphereRollEnv", "Obs", "episode_setup"]


class Obs:
    """Named indices of the observation vector (see :class:`SphereRollEnv`)."""

    POS_ERROR = slice(0, 2)  # reference - position, (x, y), m
    VEL_ERROR = slice(2, 4)  # reference velocity - velocity, m/s
    REF_ACCEL = slice(4, 6)  # reference acceleration, m/s^2
    VELOCITY = slice(6, 8)  # sphere centre velocity, m/s
    SIN_ALPHA_REL, COS_ALPHA_REL = 8, 9  # pendulum of the theta axis, alpha - theta
    SIN_BETA_REL, COS_BETA_REL = 10, 11  # pendulum of the phi axis, beta - phi
    RATE_ALPHA_REL, RATE_BETA_REL = 12, 13  # d(alpha - theta)/dt, d(beta - phi)/dt, / 10 rad/s
    RATE_SCALE = _kernels.RATE_SCALE
    DIM = _kernels.OBS_DIM


def episode_setup(task, trajectory, initial_state, rng: np.random.Generator, k: np.ndarray):
    """The path and start state of one episode.

    Returns ``(traj, state, path_params, custom)``: ``path_params`` is the 7-vector of a
    built-in path (zeros for a custom callable, ``custom`` then True).
    """
    if trajectory is not None:
        traj = as_trajectory(trajectory)
        if isinstance(traj, str):
            traj = sample_task(traj, rng)
    elif isinstance(task, str):
        traj = sample_task(task, rng)
    else:
        traj = task
    custom = not isinstance(traj, Trajectory)
    path_params = np.zeros(7) if custom else traj.path_params
    if initial_state is not None:
        state = _config.initial_state(initial_state)
    else:
        start = getattr(traj, "initial_position", None)
        if start is None:
            start = evaluate(traj, 0.0)[:2]
        start = np.asarray(start, dtype=np.float64)
        if start.shape != (2,) or not np.all(np.isfinite(start)):
            raise ValueError(f"trajectory initial_position must be finite (x, y), got {start!r}")
        theta = start[1] / (k[K_GY] * k[K_R])
        phi = start[0] / (k[K_GX] * k[K_R])
        state = np.array([theta, theta, phi, phi, 0.0, 0.0, 0.0, 0.0])  # hanging, at rest
    return traj, state, path_params, custom


class SphereRollEnv(gym.Env):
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
    only if the integration stops being finite: the state is then kept at its last finite value
    and ``info["nonfinite"]`` is True. No NaN or inf reaches the caller.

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

    def __init__(
        self,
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
    ):
        self.model = check_model(model)
        _config.configure(
            self, task=task, control_dt=control_dt, physics_dt=physics_dt,
            episode_time=episode_time, params=params, error_weight=error_weight,
            effort_weight=effort_weight, disturbance_torque=disturbance_torque,
            observation_noise=observation_noise,
        )
        render_mode = _config.render_mode(render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.control_dt))}

        self._k = model_constants(self.params, self.model)
        high = _kernels.OBS_HIGH
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

        # Batch-of-one buffers for the kernels.
        self._state = np.zeros((1, 8))
        self._action = np.zeros((1, 2))
        self._active = np.ones(1, dtype=np.bool_)
        self._paths = np.zeros((1, 7))
        self._custom = np.zeros(1, dtype=np.bool_)
        self._refs = np.zeros((1, 6))
        self._t_next = np.zeros(1)
        self._obs = np.zeros((1, _kernels.OBS_DIM))
        self._reward = np.zeros(1)
        self._aux = np.zeros((1, _kernels.AUX_DIM))
        self._torque = np.zeros((1, 2))
        self._finite = np.ones(1, dtype=np.bool_)
        self._steps = 0
        self.trajectory = None
        self._renderer = None
        self._history: list = []

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = _config.reset_options(options)
        traj, state, path_params, custom = episode_setup(
            self.task, options.get("trajectory"), options.get("initial_state"),
            self.np_random, self._k,
        )
        # Everything validated: only now change the env.
        self.trajectory = traj
        self._state[0] = state
        self._paths[0] = path_params
        self._custom[0] = custom
        self._torque[0] = 0.0
        self._steps = 0
        self._t_next[0] = 0.0
        if custom:
            self._refs[0] = evaluate(traj, 0.0)
        _kernels.observe(
            self._state, self._active, self._k, self._paths, self._custom, self._refs,
            self._t_next, self._obs, self._aux,
        )
        self._history = []
        if self.render_mode is not None:
            self._history.append((self._aux[0, :2].copy(), self._refs[0, :2].copy()))
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info(True)

    def step(self, action):
        if self.trajectory is None:
            raise gym.error.ResetNeeded("Call reset before step.")
        act = np.asarray(action, dtype=np.float64)
        if act.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {act.shape}")
        self._action[0] = act
        t_next = (self._steps + 1) * self.control_dt
        self._t_next[0] = t_next
        if self._custom[0]:
            self._refs[0] = evaluate(self.trajectory, t_next)
        bad = _kernels.step_serial(
            self._state, self._action, self._active, self._k, self.physics_dt, self.substeps,
            self.params.max_torque, self.disturbance_torque, self._paths, self._custom,
            self._refs, self._t_next, self._obs, self._reward, self._aux, self._torque,
            self._finite, self.weights,
        )
        if bad >= 0:
            raise ValueError(f"action must be finite, got {act.tolist()}")
        self._steps += 1
        terminated = not self._finite[0]
        truncated = self._steps >= self.max_steps
        if self.render_mode is not None:
            self._history.append((self._aux[0, :2].copy(), self._refs[0, :2].copy()))
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(self._reward[0]), terminated, truncated, self._info(
            self._finite[0]
        )

    def _observation(self) -> np.ndarray:
        return _config.noisy_observation(self._obs[0], self.observation_noise, self.np_random)

    def _info(self, finite) -> dict[str, Any]:
        state = self._state[0]
        return {
            "time": self._steps * self.control_dt,
            "q": state[:4].copy(),
            "qd": state[4:].copy(),
            "position": self._aux[0, :2].copy(),
            "reference": self._refs[0, :2].copy(),
            "tracking_error": float(self._aux[0, 2]),
            "torque": self._torque[0].copy(),
            "nonfinite": not finite,
        }

    # -- extras --------------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """A copy of ``(theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)``."""
        return self._state[0].copy()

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
        state = self._state[0]
        return self._renderer.draw(
            self._history,
            pendulum_angles=(state[1] - state[0], state[3] - state[2]),
            time=self.time,
            radius=self.params.radius,
        )

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame surfaces don't pickle
        return state

