"""SphereRoll3D-v0: the full 3D robot in MuJoCo, the reference for the decoupled models."""

from __future__ import annotations

import logging
import math
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from .. import checks
from ..config import ConfiguredEnv, EnvConfig, check_render_mode
from ..dynamics import MAX_POSITION, MAX_RATE, model_constants
from ..episode import check_action, noisy_observation, reset_episode
from ..observation_reward import OBS_DIM, OBS_HIGH
from ..rendering import RendererOwner
from ..trajectories import evaluate
from .kinematics import (
    AUX3D_DIM,
    AUX_ANG_X,
    AUX_ANG_Y,
    AUX_ERR,
    AUX_HEADING,
    AUX_RATE_X,
    AUX_RATE_Y,
    AUX_SLIP,
    AUX_TILT,
    AUX_TILT_FORWARD,
    AUX_TILT_SIDE,
    AUX_VX,
    AUX_VY,
    AUX_X,
    AUX_Y,
    AUX_YAW_RATE,
    QPOS_ALPHA,
    QPOS_BETA,
    observe3d,
    state_to_mujoco,
)
from .mjcf import build_model
from .scene import SceneRenderer

__all__ = ["SphereRoll3DEnv", "MUJOCO_LOGGER"]

#: MuJoCo's warnings ("the simulation is unstable", ...) go to this logger at DEBUG level
#: instead of the console and ./MUJOCO_LOG.TXT; the env counts the instability warnings itself
#: (``info["nonfinite"]``). Importing the env installs the handler for the whole process.
MUJOCO_LOGGER = logging.getLogger("sphere_env.robot3d.mujoco")


def _log_mujoco_warning(message: str) -> None:
    MUJOCO_LOGGER.debug("MuJoCo warning: %s", message)


mujoco.set_mju_user_warning(_log_mujoco_warning)

# Bound of the axle-tilt entry of SphereRoll3D-v2's observation (rad).
TILT_HIGH = np.float32(np.pi / 2)
# Reset is refused for a penetration settling that takes longer than this (s).
_SETTLE_TIME = 0.5


class SphereRoll3DEnv(SceneRenderer, ConfiguredEnv, RendererOwner, gym.Env):
    r"""The full 3D spherical rolling robot in MuJoCo, with SphereRoll-v1's interface.

    ## Description

    The robot of Kayacan, Bayraktaroglu and Saeys without the decoupling: a free spherical
    shell rolling on a flat floor, a pendulum on a 2-DOF gimbal at its centre (hinge ``alpha``
    about the shell's drive axle, then hinge ``beta`` about the gimbal ring's y axis) and two
    motors between shell and pendulum, simulated by MuJoCo (RK4, contact tuned for rolling
    without slip, see :data:`CONTACT`). Both rolling axes interact here: rolling sideways
    tilts the axle, and rolling forward on a tilted axle turns the robot. The decoupled models
    (SphereRoll-v0, -v1) neglect exactly this, and this env is the reference they are judged
    against (``python -m studies.validate``).

    Tasks, trajectory objects, reset options, actions, observation layout, reward and ``info``
    keys are those of SphereRoll-v1, so every policy runs on it unchanged.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``(tau_x, tau_y) / max_torque``, saturated at the bounds.
    ``tau_x`` drives hinge ``alpha`` (rolling about the axle, along the ground y axis at
    heading 0), ``tau_y`` hinge ``beta``. A non-finite action or one of the wrong shape raises
    ``ValueError`` and leaves the env as it was.

    ## Observation Space

    ``Box(-high, high, (14,), float32)``, the layout of SphereRoll-v1 (:class:`~sphere_env.Obs`),
    ground frame, every entry clipped to its bound:

    | Index | Observation                                           | Unit     | Bound |
    |-------|-------------------------------------------------------|----------|-------|
    | 0, 1  | position error, reference - centre position (x, y)    | m        | 10    |
    | 2, 3  | velocity error, reference - centre velocity (x, y)    | m/s      | 10    |
    | 4, 5  | reference acceleration (x, y)                         | m/s^2    | 10    |
    | 6, 7  | sphere centre velocity (x, y)                         | m/s      | 10    |
    | 8, 9  | sin, cos of the pendulum angle ``a_x``                | -        | 1     |
    | 10, 11| sin, cos of the pendulum angle ``a_y``                | -        | 1     |
    | 12    | d a_x / dt / 10                                       | 10 rad/s | 10    |
    | 13    | d a_y / dt / 10                                       | 10 rad/s | 10    |

    ``a_x``, ``a_y`` are the pendulum's angles from the downward vertical in the ground frame:
    with ``u`` the unit vector from the sphere's centre to the pendulum's centre of mass,
    ``u = R_x(a_x) R_y(a_y) (0, 0, -1)``, i.e. ``a_x = atan2(u_y, -u_z)`` (the tilt in the
    y-z plane, in ``(-pi, pi]``) and ``a_y = atan2(-u_x, sqrt(u_y^2 + u_z^2))`` (in
    ``[-pi/2, pi/2]``). In straight-line motion about the x axle ``a_x = alpha - theta`` of
    SphereRoll-v1 exactly, and in motion about y ``a_y = beta - phi`` while
    ``|beta - phi| < pi/2``; so the observation equals v1's in straight-line motion.
    With ``observation_noise > 0`` Gaussian noise is added before clipping, as in v1.

    v2 (``observe_tilt=True``) appends entry 14, the axle's tilt ``info["axle_tilt"]``
    (rad, bound ``pi/2``), which the heading-frame errors do not show: rolling forward on a
    tilted axle turns the robot, so a memoryless policy needs it to steer.

    ## Rewards

    As in SphereRoll-v1: ``r = -control_dt * (error_weight * |p_ref - p| + effort_weight *
    |a|^2)`` with ``p`` the centre's ground position and ``a`` the saturated action.

    ## Starting State

    As in SphereRoll-v1, at rest with the pendulum hanging, at the path's start, the axle
    along the ground x axis. ``reset(options={"initial_state": s})`` takes v1's 8-vector
    ``(theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)`` and converts it with
    :func:`state_to_mujoco` (centre at ``(-R phi, R theta)``, resting on the floor at the
    settled contact depth); ``reset(options={"trajectory": traj})`` sets the path.

    ## Episode End

    Truncated after ``episode_time`` s, as in v1. Terminated only if MuJoCo's integration
    stops being finite (or MuJoCo flags a bad acceleration), or the state leaves the decoupled
    envs' physical bounds (the centre beyond 1e3 m, a velocity above 1e4 in SI units): the
    state is then kept at its last finite value and ``info["nonfinite"]`` is True. No NaN or
    inf reaches the caller.

    ``info`` holds v1's keys: ``time``, ``q`` and ``qd`` (the decoupled coordinates the 3D
    state corresponds to: ``theta = y / R``, ``phi = -x / R``, ``alpha = theta + a_x``,
    ``beta = phi + a_y`` and their rates, so that v1's observation of ``q`` is this one),
    ``position``, ``reference``, ``tracking_error``, ``torque``, ``nonfinite``; and the 3D
    extras ``heading`` (rad, the axle's direction on the ground measured from the x axis; 0 at
    reset; ill-defined while the axle stands vertical), ``axle_tilt`` (rad, the axle's angle
    above the horizontal), ``slip_speed`` (m/s, the horizontal velocity of the shell's
    material point at the contact point; MuJoCo's contact is soft, the shell sinks slightly
    into the floor and the contact point is halfway into that depth),
    ``yaw_rate`` (rad/s, the shell's angular velocity about the vertical), ``mujoco_warnings``
    (MuJoCo's instability warnings so far this episode; each ends the episode),
    ``pendulum_tilt`` (rad, the pendulum's angles ``(a_x, a_y)`` from the vertical as above but
    in the heading frame, whose x axis is the axle's ground projection), ``qpos`` and
    ``qvel`` (MuJoCo's state).

    ## Arguments

    ``gym.make("SphereRoll3D-v0", task="step", control_dt=0.01, physics_dt=0.001,
    episode_time=None, params=None, render_mode=None)``, and v1's ``error_weight``,
    ``effort_weight``, ``disturbance_torque``, ``observation_noise``; plus ``width``,
    ``height`` (pixels of ``rgb_array`` frames) and ``frame`` (``"ground"`` for v0, ``"heading"``
    for v1 and v2, set by the id) and ``observe_tilt`` (True for v2). ``control_dt`` must be a
    whole multiple of ``physics_dt``: one step is ``mujoco.mj_step(model, data, nstep)`` in C.
    ``render_mode="rgb_array"`` needs an offscreen OpenGL context (``MUJOCO_GL=egl`` or
    ``osmesa``; this module selects EGL on a headless Linux machine if ``MUJOCO_GL`` is unset);
    its frames show the episode's reference path (orange) and the robot's trail (blue).

    The attribute ``model`` is ``"rolling"``: the decoupled model whose coordinates and sign
    conventions (``x = -R phi``, ``y = R theta``) ``info["q"]`` uses, so model-based
    controllers written for v1 find their constants. MuJoCo's model and data are
    ``mj_model`` and ``mj_data``.

    ## Version History

    - v2 (``frame="heading"``, ``observe_tilt=True``): v1 with the axle tilt as a 15th
      observation entry; physics, reward and ``info`` as in v1.
    - v1 (``frame="heading"``): the observation in the robot's heading frame. Its x' axis is
      the axle's ground projection (``info["heading"]`` from the ground x axis), y' the rolling
      direction ``(-sin h, cos h)``: errors, reference acceleration and velocity are rotated into
      it, and the pendulum angles are its tilts about x' (forward) and y' (sideways) with their
      current rates (including the frame's turning). The decoupled models never yaw, so their
      ground frame is their heading frame: every policy made for SphereRoll-v1 runs on v1
      unchanged, and the v1 LQR tracks the paper circle here about as well as on
      SphereRoll-v1. Reward and ``info`` (ground frame) as in v0.
    - v0 (``frame="ground"``): first version (MuJoCo, RK4 at 1 ms, free shell, pendulum on a
      gimbal at the centre), observation in the ground frame. Once the robot turns, its axle no
      longer points along x and the ground-frame errors reach the wrong motor: policies for the
      decoupled models drift off by metres.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}
    _transient = ("_renderer", "_render_data_cache", "_energy_data")

    def __init__(
        self,
        *,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        frame: str = "ground",
        observe_tilt: bool = False,
        **kwargs: Any,
    ):
        self.model = "rolling"
        self.frame = checks.choice(frame, "frame", ("ground", "heading"))
        if not isinstance(observe_tilt, (bool, np.bool_)):
            raise ValueError(f"observe_tilt must be True or False, got {observe_tilt!r}")
        self.observe_tilt = bool(observe_tilt)
        self.config = EnvConfig.from_kwargs(**kwargs)
        if self.config.randomize:
            raise ValueError("randomize must be None for SphereRoll3D (the MuJoCo model is fixed)")
        render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        # the largest frame is MuJoCo's offscreen buffer (see the MJCF)
        self.width = checks.integer(width, "width", 16, 1280, "pixels")
        self.height = checks.integer(height, "height", 16, 960, "pixels")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.control_dt))}

        self._k = model_constants(self.params, "rolling")
        self._weights = np.array(self.weights)
        high = np.append(OBS_HIGH, TILT_HIGH) if self.observe_tilt else OBS_HIGH
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

        self.mj_model = build_model(self.params, self.physics_dt)
        self.mj_data = mujoco.MjData(self.mj_model)
        self._target_mocap = self.mj_model.body("target").mocapid[0]
        # MuJoCo's "the simulation is unstable" warnings (it then resets or zeroes inputs)
        self._bad_warnings = [
            int(getattr(mujoco.mjtWarning, name))
            for name in ("mjWARN_BADQACC", "mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADCTRL")
        ]
        self.contact_height = self._settled_height()

        self._obs = np.zeros(OBS_DIM)
        self._aux = np.zeros(AUX3D_DIM)
        self._ref = np.zeros(6)
        self._torque = np.zeros(2)
        self._finite = True
        self._steps = 0
        self.trajectory = None
        self._renderer = None

    # -- model set-up ---------------------------------------------------------------------------
    def _settled_height(self) -> float:
        """Height of the centre of the robot resting on the floor (the contact is soft)."""
        data = self.mj_data
        mujoco.mj_resetData(self.mj_model, data)
        data.qpos[2] = self.params.radius
        steps = max(1, round(_SETTLE_TIME / self.physics_dt))
        mujoco.mj_step(self.mj_model, data, steps)
        height = float(data.qpos[2])
        if not math.isfinite(height) or abs(height - self.params.radius) > 0.01 * height:
            raise RuntimeError(f"the resting robot did not settle on the floor (height {height})")
        return height

    # -- gymnasium API ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        traj, state, _path, _custom = reset_episode(self.task, options, self.np_random, self._k)
        qpos, qvel = state_to_mujoco(state, self.params, self.contact_height)
        # Everything validated: only now change the env.
        self.trajectory = traj
        model, data = self.mj_model, self.mj_data
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        mujoco.mj_forward(model, data)
        self._torque[:] = 0.0
        self._steps = 0
        self._finite = True
        self.mujoco_warnings = 0  # MuJoCo's instability warnings this episode
        self._ref[:] = evaluate(traj, 0.0)
        self._trail = [data.qpos[:2].copy()]  # the centre's ground track, for render()
        self._planned = None
        self._observe(0.0)
        return self._observation(), self._info()

    def step(self, action):
        self._begin_step(action)
        mujoco.mj_step(self.mj_model, self.mj_data, self.substeps)
        return self._end_step()

    # A step in three parts, so that the vector env can run the middle one, MuJoCo's
    # integration (which releases the GIL), on several threads at once.
    def _begin_step(self, action) -> None:
        """Check ``action`` and set the motors; raises before anything changes."""
        act = check_action(action, self.trajectory is not None)
        ax, ay = float(act[0]), float(act[1])
        if not (math.isfinite(ax) and math.isfinite(ay)):
            raise ValueError(f"action must be finite, got {act.tolist()}")
        ax = min(max(ax, -1.0), 1.0)
        ay = min(max(ay, -1.0), 1.0)
        t_next = (self._steps + 1) * self.control_dt
        ref = evaluate(self.trajectory, t_next)  # may raise: nothing changed yet
        max_torque = self.params.max_torque
        self._torque[0] = ax * max_torque
        self._torque[1] = ay * max_torque
        data = self.mj_data
        self._pending = (ax * ax + ay * ay, ref, data.qpos.copy(), data.qvel.copy())
        self._bad_before = self._warning_count()
        data.ctrl[0] = self._torque[0] + self.disturbance_torque[0]
        data.ctrl[1] = self._torque[1] + self.disturbance_torque[1]

    def _end_step(self):
        """Observe the state MuJoCo reached (or restore the last finite one)."""
        act_sq, ref, qpos0, qvel0 = self._pending
        model, data = self.mj_model, self.mj_data
        warned = self._warning_count() - self._bad_before
        self.mujoco_warnings += warned
        # a state beyond the physical bounds (as in the decoupled envs) counts as non-finite
        finite = (
            warned == 0
            and bool(np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())
            and bool(np.abs(data.qpos[:2]).max() <= MAX_POSITION)
            and bool(np.abs(data.qvel).max() <= MAX_RATE)
        )
        if not finite:  # keep the last finite state
            mujoco.mj_resetData(model, data)
            data.qpos[:] = qpos0
            data.qvel[:] = qvel0
            mujoco.mj_forward(model, data)
        self._finite = finite
        self._steps += 1
        if self.render_mode is not None:
            self._trail.append(self.mj_data.qpos[:2].copy())
        self._ref[:] = ref
        reward = self._observe(act_sq)
        terminated = not finite
        truncated = self._steps >= self.max_steps
        return self._observation(), float(reward), terminated, truncated, self._info()

    def _observe(self, act_sq: float) -> float:
        data = self.mj_data
        return observe3d(
            data.qpos,
            data.qvel,
            self._ref,
            self.params.radius,
            act_sq,
            self._weights,
            self.control_dt,
            self._obs,
            self._aux,
            self.frame == "heading",
        )

    def _warning_count(self) -> int:
        warning = self.mj_data.warning
        return sum(warning[i].number for i in self._bad_warnings)

    def _observation(self) -> np.ndarray:
        obs = noisy_observation(self._obs, self.observation_noise, self.np_random)
        if not self.observe_tilt:
            return obs
        tilt = self._aux[AUX_TILT]
        if self.observation_noise > 0.0:
            tilt += self.observation_noise * self.np_random.standard_normal()
        return np.append(obs, np.float32(np.clip(tilt, -TILT_HIGH, TILT_HIGH)))

    def _info(self) -> dict[str, Any]:
        aux = self._aux
        data = self.mj_data
        state = self.state
        return {
            "time": self._steps * self.control_dt,
            "q": state[:4],
            "qd": state[4:],
            "position": aux[AUX_X : AUX_Y + 1].copy(),
            "reference": self._ref[:2].copy(),
            "tracking_error": float(aux[AUX_ERR]),
            "torque": self._torque.copy(),
            "nonfinite": not self._finite,
            "mujoco_warnings": self.mujoco_warnings,
            "heading": float(aux[AUX_HEADING]),
            "axle_tilt": float(aux[AUX_TILT]),
            "slip_speed": float(aux[AUX_SLIP]),
            "yaw_rate": float(aux[AUX_YAW_RATE]),
            "pendulum_tilt": aux[AUX_TILT_FORWARD : AUX_TILT_SIDE + 1].copy(),
            "qpos": data.qpos.copy(),
            "qvel": data.qvel.copy(),
        }

    # -- extras ---------------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The decoupled state ``(theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)``.

        ``theta = y / R``, ``phi = -x / R`` (rolling model), ``alpha = theta + a_x``,
        ``beta = phi + a_y`` with the pendulum angles of the observation, and their rates.
        """
        aux = self._aux
        radius = self.params.radius
        theta, phi = aux[AUX_Y] / radius, -aux[AUX_X] / radius
        dtheta, dphi = aux[AUX_VY] / radius, -aux[AUX_VX] / radius
        return np.array(
            [
                theta,
                theta + aux[AUX_ANG_X],
                phi,
                phi + aux[AUX_ANG_Y],
                dtheta,
                dtheta + aux[AUX_RATE_X],
                dphi,
                dphi + aux[AUX_RATE_Y],
            ]
        )

    @property
    def time(self) -> float:
        return self._steps * self.control_dt

    @property
    def shell_angular_velocity(self) -> np.ndarray:
        """The shell's angular velocity in the ground frame, rad/s."""
        data = self.mj_data
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, data.qpos[3:7])
        return rot.reshape(3, 3) @ data.qvel[3:6]

    def hinge_angles(self) -> np.ndarray:
        """The gimbal's hinge angles ``(alpha, beta)`` in rad, relative to the shell.

        The motor work over a control step is ``info["torque"] @ (change of these)``, since
        the torque is held constant over the step.
        """
        return self.mj_data.qpos[QPOS_ALPHA : QPOS_BETA + 1].copy()

    def energy(self) -> float:
        """Total mechanical energy (kinetic + gravitational potential) of the robot, J."""
        scratch = getattr(self, "_energy_data", None)
        if scratch is None:
            scratch = self._energy_data = mujoco.MjData(self.mj_model)
        scratch.qpos[:] = self.mj_data.qpos
        scratch.qvel[:] = self.mj_data.qvel
        mujoco.mj_forward(self.mj_model, scratch)
        return float(scratch.energy[0] + scratch.energy[1])
