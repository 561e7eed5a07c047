"""SphereRoll3D-v0: the full 3D robot in MuJoCo, the reference for the decoupled models.

Needs the optional extra ``pip install 'sphereroll[mujoco]'``; the rest of the package never
imports MuJoCo. The model is generated from a :class:`~sphere_env.params.SphereParams`
(:func:`build_mjcf`, :func:`build_model`):

- a free-floating spherical shell of mass ``Ms`` with the thin-shell inertia
  ``Is = 2/3 Ms R^2`` of eq. (21) about its centre, rolling on a flat floor;
- a pendulum of mass ``mp`` whose centre of mass lies ``pendulum_length`` below the sphere's
  centre, with ``pendulum_inertia`` about its centre of mass for both swing axes (so its
  energies match the decoupled models');
- a 2-DOF gimbal at the sphere's centre: hinge ``alpha`` about the shell's x axle (driven by
  ``tau_x``), then hinge ``beta`` about the y axis of the intermediate (gimbal ring) frame
  (driven by ``tau_y``). Both hinges sit in the pendulum body (MuJoCo composes the joints of
  one body in order), so there is no massless ring body;
- two motors acting between shell and pendulum on those hinges;
- contact tuned for rolling without slip (condim 3, friction 1, elliptic cones,
  ``impratio`` 10, 10 noslip iterations, ``solref="0.002 1"``,
  ``solimp="0.99 0.999 0.001"``), integrated with RK4.

Works with mujoco 3.x and 4.x (in 4.x the simulator lives in ``mujoco-core`` and
``MjData.qM`` is gone; nothing here uses it).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any

# Offscreen rendering: pick EGL on a headless Linux box unless the user chose a backend.
# MuJoCo reads MUJOCO_GL when it is first imported, so this has to come before the import.
if (
    sys.platform.startswith("linux")
    and "mujoco" not in sys.modules
    and "MUJOCO_GL" not in os.environ
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
):
    os.environ["MUJOCO_GL"] = "egl"

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
from gymnasium import spaces  # noqa: E402

from . import _config, _kernels  # noqa: E402
from .dynamics import model_constants  # noqa: E402
from .params import SphereParams, as_params  # noqa: E402
from .sphere_roll import episode_setup  # noqa: E402
from .trajectories import evaluate  # noqa: E402

__all__ = ["SphereRoll3DEnv", "build_mjcf", "build_model", "state_to_mujoco", "CONTACT"]

#: Contact and solver settings that give rolling without slip (see MODEL_NOTES).
CONTACT = {
    "condim": 3,
    "friction": 1.0,
    "cone": "elliptic",
    "impratio": 10.0,
    "noslip_iterations": 10,
    "solref": "0.002 1",
    "solimp": "0.99 0.999 0.001",
}

#: Inertia of the pendulum about its own long axis, as a fraction of ``pendulum_inertia``.
#: The decoupled models have no such term (their pendulum is a rod); MuJoCo needs a positive
#: one. The results hardly depend on it: 1e-6 instead of 0.01 changes the decoupling study's
#: errors by under 0.1 %.
PENDULUM_AXIAL_INERTIA_RATIO = 0.01

# qpos layout: shell position (3), shell quaternion (4, w x y z), hinge alpha, hinge beta.
# qvel layout: shell linear velocity (3, world), shell angular velocity (3, shell frame),
# hinge rates.
QPOS_ALPHA, QPOS_BETA = 7, 8
QVEL_ALPHA, QVEL_BETA = 6, 7

# aux layout of the observation kernel.
AUX_X, AUX_Y, AUX_ERR, AUX_HEADING, AUX_TILT, AUX_SLIP = range(6)
AUX_ANG_X, AUX_ANG_Y, AUX_RATE_X, AUX_RATE_Y, AUX_VX, AUX_VY = range(6, 12)
AUX_TILT_FORWARD, AUX_TILT_SIDE, AUX_YAW_RATE = 12, 13, 14
AUX3D_DIM = 15

# Reset is refused for a penetration settling that takes longer than this (s).
_SETTLE_TIME = 0.5


def build_mjcf(params: SphereParams | dict | None = None, physics_dt: float = 0.001) -> str:
    """MJCF text of the robot for ``params`` and the integrator time step ``physics_dt`` (s).

    Parameters
    ----------
    params : SphereParams, dict or None
        The robot (defaults: the paper's Section V values).
    physics_dt : float
        MuJoCo time step in s, in (0, inf). The contact time constant is 0.002 s; MuJoCo
        raises it to ``2 * physics_dt`` for larger steps, which softens the contact.

    Returns
    -------
    str
        A complete MJCF document (RK4 integrator, elliptic friction cones, noslip solver).
    """
    p = as_params(params)
    dt = _config.positive_time(physics_dt, "physics_dt")
    radius, length = p.radius, p.pendulum_length
    i_s, i_p = p.sphere_inertia, p.pendulum_inertia
    i_axial = PENDULUM_AXIAL_INERTIA_RATIO * i_p
    c = CONTACT
    contact = (
        f'condim="{c["condim"]}" friction="{c["friction"]} 0 0" '
        f'solref="{c["solref"]}" solimp="{c["solimp"]}"'
    )
    bob = min(0.15 * radius, 0.5 * length)  # visual only (the inertia is set above)
    rod = 0.04 * radius
    return f"""<mujoco model="sphereroll3d">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt!r}" integrator="RK4" gravity="0 0 {-p.gravity!r}" cone="{c['cone']}"
          impratio="{c['impratio']}" noslip_iterations="{c['noslip_iterations']}">
    <flag energy="enable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.85"
             rgb2="0.7 0.7 0.7" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <texture name="shell" type="cube" builtin="checker" rgb1="0.2 0.4 0.8"
             rgb2="0.9 0.9 0.95" width="64" height="64"/>
    <material name="shell" texture="shell" rgba="1 1 1 0.35"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" {contact}/>
    <body name="target" mocap="true" pos="0 0 0">
      <geom name="target" type="cylinder" size="{0.25 * radius!r} 0.001" rgba="0.9 0.2 0.2 0.8"
            contype="0" conaffinity="0"/>
    </body>
    <body name="shell" pos="0 0 {radius!r}">
      <freejoint name="shell"/>
      <inertial pos="0 0 0" mass="{p.sphere_mass!r}" diaginertia="{i_s!r} {i_s!r} {i_s!r}"/>
      <geom name="shell" type="sphere" size="{radius!r}" material="shell" {contact}/>
      <geom name="axle" type="capsule" fromto="{-0.95 * radius!r} 0 0 {0.95 * radius!r} 0 0"
            size="{rod!r}" rgba="0.3 0.3 0.3 1" contype="0" conaffinity="0"/>
      <camera name="track" mode="track" pos="0 {-6 * radius!r} {4 * radius!r}"
              xyaxes="1 0 0 0 0.55 0.83"/>
      <body name="pendulum">
        <joint name="alpha" type="hinge" axis="1 0 0" pos="0 0 0"/>
        <joint name="beta" type="hinge" axis="0 1 0" pos="0 0 0"/>
        <inertial pos="0 0 {-length!r}" mass="{p.pendulum_mass!r}"
                  diaginertia="{i_p!r} {i_p!r} {i_axial!r}"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 {-length!r}" size="{rod!r}"
              rgba="0.8 0.5 0.1 1" contype="0" conaffinity="0"/>
        <geom name="bob" type="sphere" pos="0 0 {-length!r}" size="{bob!r}"
              rgba="0.9 0.6 0.1 1" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau_x" joint="alpha" gear="1"/>
    <motor name="tau_y" joint="beta" gear="1"/>
  </actuator>
</mujoco>
"""


def build_model(params: SphereParams | dict | None = None, physics_dt: float = 0.001):
    """Compile :func:`build_mjcf` into a model.

    Parameters
    ----------
    params : SphereParams, dict or None
    physics_dt : float
        MuJoCo time step in s.

    Returns
    -------
    mujoco.MjModel
        Bodies ``shell`` (free joint) and ``pendulum`` (hinges ``alpha``, ``beta``), motors
        ``tau_x``, ``tau_y``, the ``floor`` and a mocap ``target`` marker (visual only).
    """
    return mujoco.MjModel.from_xml_string(build_mjcf(params, physics_dt))


def _quat_about(axis: int, angle: float) -> np.ndarray:
    quat = np.zeros(4)
    quat[0] = math.cos(0.5 * angle)
    quat[1 + axis] = math.sin(0.5 * angle)
    return quat


def state_to_mujoco(state, params: SphereParams | dict | None = None, height: float | None = None):
    """``(qpos, qvel)`` of the 3D robot for a decoupled state in SphereRoll-v1's coordinates.

    ``state = (theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta)`` (rolling model,
    ``x = -R phi``, ``y = R theta``) becomes: the centre at ``(-R phi, R theta, height)``; the
    drive axle horizontal along the ground x axis (heading 0, no tilt), the shell turned by
    ``-theta`` about it; hinge angles ``alpha`` and ``beta - phi``, so the pendulum's absolute
    orientation is ``R_x(alpha - theta) R_y(beta - phi)``; centre velocity
    ``(-R dphi, R dtheta, 0)`` and shell angular velocity ``(-dtheta, -dphi, 0)`` (rolling
    without slip); hinge rates ``dalpha`` and ``dbeta``. This is exact for motion about one
    axis; with both, the decoupled coordinates do not define a unique 3D pose (the shell's
    rotation about y would tilt the axle), and this is the pose with the axle level.

    Parameters
    ----------
    state : array_like, shape (8,)
    params : SphereParams, dict or None
    height : float, optional
        Height of the centre in m, in (0, inf); default ``radius`` (the env uses the height
        at which the resting robot settles into the soft contact).

    Returns
    -------
    qpos : ndarray, shape (9,)
        Centre position (3), shell quaternion (4, ``w x y z``), hinge angles ``alpha``, ``beta``.
    qvel : ndarray, shape (8,)
        Centre velocity (3, world frame), shell angular velocity (3, shell frame), hinge rates.
    """
    p = as_params(params)
    s = _config.initial_state(state)
    if height is not None:
        try:
            height = float(height)
        except (TypeError, ValueError):
            raise ValueError(f"height must be a length in (0, inf) m, got {height!r}") from None
        if not (math.isfinite(height) and height > 0.0):
            raise ValueError(f"height must be a length in (0, inf) m, got {height!r}")

    theta, alpha, phi, beta, dtheta, dalpha, dphi, dbeta = s
    radius = p.radius
    qpos = np.zeros(9)
    qpos[0:3] = (-radius * phi, radius * theta, radius if height is None else float(height))
    qpos[3:7] = _quat_about(0, -theta)
    qpos[QPOS_ALPHA] = alpha
    qpos[QPOS_BETA] = beta - phi
    qvel = np.zeros(8)
    qvel[0:3] = (-radius * dphi, radius * dtheta, 0.0)
    # shell angular velocity (-dtheta, -dphi, 0) in the world, expressed in the shell frame
    ct, st = math.cos(theta), math.sin(theta)
    qvel[3:6] = (-dtheta, -dphi * ct, -dphi * st)
    qvel[QVEL_ALPHA] = dalpha
    qvel[QVEL_BETA] = dbeta
    return qpos, qvel


@numba.njit(cache=True)
def _observe3d(qpos, qvel, ref, radius, obs, aux):
    """Observation (SphereRoll-v1 layout) and 3D extras from ``qpos``, ``qvel``."""
    w, qx, qy, qz = qpos[3], qpos[4], qpos[5], qpos[6]
    norm = math.sqrt(w * w + qx * qx + qy * qy + qz * qz)
    w, qx, qy, qz = w / norm, qx / norm, qy / norm, qz / norm
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - w * qz)
    r02 = 2.0 * (qx * qz + w * qy)
    r10 = 2.0 * (qx * qy + w * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - w * qx)
    r20 = 2.0 * (qx * qz - w * qy)
    r21 = 2.0 * (qy * qz + w * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    # shell angular velocity in the world
    lx, ly, lz = qvel[3], qvel[4], qvel[5]
    wx = r00 * lx + r01 * ly + r02 * lz
    wy = r10 * lx + r11 * ly + r12 * lz
    wz = r20 * lx + r21 * ly + r22 * lz
    h1, h2 = qpos[7], qpos[8]
    c1, s1, c2, s2 = math.cos(h1), math.sin(h1), math.cos(h2), math.sin(h2)
    # second hinge axis (gimbal ring's y) and the pendulum's unit direction, shell frame
    e2x, e2y, e2z = 0.0, c1, s1
    ulx, uly, ulz = -s2, c2 * s1, -c2 * c1
    ux = r00 * ulx + r01 * uly + r02 * ulz
    uy = r10 * ulx + r11 * uly + r12 * ulz
    uz = r20 * ulx + r21 * uly + r22 * ulz
    gx = r00 * e2x + r01 * e2y + r02 * e2z
    gy = r10 * e2x + r11 * e2y + r12 * e2z
    gz = r20 * e2x + r21 * e2y + r22 * e2z
    # pendulum angular velocity: shell + hinge alpha about the axle + hinge beta about the ring
    pwx = wx + qvel[6] * r00 + qvel[7] * gx
    pwy = wy + qvel[6] * r10 + qvel[7] * gy
    pwz = wz + qvel[6] * r20 + qvel[7] * gz
    dux = pwy * uz - pwz * uy
    duy = pwz * ux - pwx * uz
    duz = pwx * uy - pwy * ux
    # pendulum angles from the downward vertical: u = R_x(ang_x) R_y(ang_y) (0, 0, -1)
    rho2 = uy * uy + uz * uz
    rho = math.sqrt(rho2)
    if rho < 1e-12:
        rho = 1e-12
        rho2 = 1e-24
    ang_x = math.atan2(uy, -uz)
    ang_y = math.atan2(-ux, rho)
    rate_x = (-uz * duy + uy * duz) / rho2
    rate_y = -dux * rho + ux * (uy * duy + uz * duz) / rho
    px, py, pz = qpos[0], qpos[1], qpos[2]
    vx, vy = qvel[0], qvel[1]
    ex = ref[0] - px
    ey = ref[1] - py
    obs[0] = _kernels._clip(ex, 10.0)
    obs[1] = _kernels._clip(ey, 10.0)
    obs[2] = _kernels._clip(ref[2] - vx, 10.0)
    obs[3] = _kernels._clip(ref[3] - vy, 10.0)
    obs[4] = _kernels._clip(ref[4], 10.0)
    obs[5] = _kernels._clip(ref[5], 10.0)
    obs[6] = _kernels._clip(vx, 10.0)
    obs[7] = _kernels._clip(vy, 10.0)
    obs[8] = _kernels._clip(math.sin(ang_x), 1.0)
    obs[9] = _kernels._clip(math.cos(ang_x), 1.0)
    obs[10] = _kernels._clip(math.sin(ang_y), 1.0)
    obs[11] = _kernels._clip(math.cos(ang_y), 1.0)
    obs[12] = _kernels._clip(rate_x / _kernels.RATE_SCALE, 10.0)
    obs[13] = _kernels._clip(rate_y / _kernels.RATE_SCALE, 10.0)
    aux[0] = px
    aux[1] = py
    aux[2] = math.sqrt(ex * ex + ey * ey)
    heading = math.atan2(r10, r00)
    aux[3] = heading  # the axle's direction on the ground
    aux[4] = math.asin(min(1.0, max(-1.0, r20)))  # axle tilt above the horizontal
    # velocity of the shell's material point at the contact (rolling: zero). MuJoCo's soft
    # contact lets the shell sink by depth = radius - pz and puts the contact point halfway
    # into it, (radius + pz) / 2 below the centre; off the floor, the shell's lowest point.
    below = 0.5 * (radius + min(pz, radius))
    sx = vx - below * wy
    sy = vy + below * wx
    aux[5] = math.sqrt(sx * sx + sy * sy)
    aux[6] = ang_x
    aux[7] = ang_y
    aux[8] = rate_x
    aux[9] = rate_y
    aux[10] = vx
    aux[11] = vy
    # pendulum angles in the heading frame (x along the axle's ground projection)
    ch, sh = math.cos(heading), math.sin(heading)
    hx = ch * ux + sh * uy
    hy = -sh * ux + ch * uy
    aux[12] = math.atan2(hy, -uz)
    aux[13] = math.atan2(-hx, math.sqrt(hy * hy + uz * uz))
    aux[14] = wz


class SphereRoll3DEnv(gym.Env):
    r"""The full 3D spherical rolling robot in MuJoCo, with SphereRoll-v1's interface.

    ## Description

    The robot of Kayacan, Bayraktaroglu and Saeys without the decoupling: a free spherical
    shell rolling on a flat floor, a pendulum on a 2-DOF gimbal at its centre (hinge ``alpha``
    about the shell's drive axle, then hinge ``beta`` about the gimbal ring's y axis) and two
    motors between shell and pendulum, simulated by MuJoCo (RK4, contact tuned for rolling
    without slip, see :data:`CONTACT`). Both rolling axes interact here: rolling sideways
    tilts the axle, and rolling forward on a tilted axle turns the robot. The decoupled models
    (SphereRoll-v0, -v1) neglect exactly this, and this env is the reference they are judged
    against (``python -m sphere_env.validate``).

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
    stops being finite (or MuJoCo flags a bad acceleration): the state is then kept at its last
    finite value and ``info["nonfinite"]`` is True. No NaN or inf reaches the caller.

    ``info`` holds v1's keys: ``time``, ``q`` and ``qd`` (the decoupled coordinates the 3D
    state corresponds to: ``theta = y / R``, ``phi = -x / R``, ``alpha = theta + a_x``,
    ``beta = phi + a_y`` and their rates, so that v1's observation of ``q`` is this one),
    ``position``, ``reference``, ``tracking_error``, ``torque``, ``nonfinite``; and the 3D
    extras ``heading`` (rad, the axle's direction on the ground measured from the x axis; 0 at
    reset; ill-defined while the axle stands vertical), ``axle_tilt`` (rad, the axle's angle
    above the horizontal), ``slip_speed`` (m/s, the horizontal velocity of the shell's
    material point at the contact point; MuJoCo's contact is soft, the shell sinks about
    5e-7 m into the floor at the defaults and the contact point is halfway into that depth),
    ``yaw_rate`` (rad/s, the shell's angular velocity about the vertical),
    ``pendulum_tilt`` (rad, the pendulum's angles ``(a_x, a_y)`` from the vertical as above but
    in the heading frame, whose x axis is the axle's ground projection), ``qpos`` and
    ``qvel`` (MuJoCo's state).

    ## Arguments

    ``gym.make("SphereRoll3D-v0", task="step", control_dt=0.01, physics_dt=0.001,
    episode_time=None, params=None, render_mode=None)``, and v1's ``error_weight``,
    ``effort_weight``, ``disturbance_torque``, ``observation_noise``; plus ``width``,
    ``height`` (pixels of ``rgb_array`` frames). ``control_dt`` must be a whole multiple of
    ``physics_dt``: one step is ``mujoco.mj_step(model, data, nstep)`` in C.
    ``render_mode="rgb_array"`` needs an offscreen OpenGL context (``MUJOCO_GL=egl`` or
    ``osmesa``; this module selects EGL on a headless Linux machine if ``MUJOCO_GL`` is unset).

    The attribute ``model`` is ``"rolling"``: the decoupled model whose coordinates and sign
    conventions (``x = -R phi``, ``y = R theta``) ``info["q"]`` uses, so model-based
    controllers written for v1 find their constants. MuJoCo's model and data are
    ``mj_model`` and ``mj_data``.

    ## Version History

    - v0: first version (MuJoCo, RK4 at 1 ms, free shell, pendulum on a gimbal at the
      centre).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        task="step",
        control_dt: float = 0.01,
        physics_dt: float = 0.001,
        episode_time: float | None = None,
        params: SphereParams | dict | None = None,
        render_mode: str | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 0.01,
        disturbance_torque=(0.0, 0.0),
        observation_noise: float = 0.0,
        width: int = 480,
        height: int = 360,
    ):
        self.model = "rolling"
        _config.configure(
            self, task=task, control_dt=control_dt, physics_dt=physics_dt,
            episode_time=episode_time, params=params, error_weight=error_weight,
            effort_weight=effort_weight, disturbance_torque=disturbance_torque,
            observation_noise=observation_noise,
        )
        render_mode = _config.render_mode(render_mode, self.metadata["render_modes"])
        for name, value, largest in (("width", width, 1280), ("height", height, 960)):
            is_int = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            if not (is_int and 16 <= value <= largest):  # largest: the offscreen buffer
                raise ValueError(f"{name} must be an integer in [16, {largest}] pixels, "
                                 f"got {value!r}")
        self.width, self.height = int(width), int(height)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.control_dt))}

        self._k = model_constants(self.params, "rolling")
        self.observation_space = spaces.Box(-_kernels.OBS_HIGH, _kernels.OBS_HIGH,
                                            dtype=np.float32)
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

        self._obs = np.zeros(_kernels.OBS_DIM)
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
        options = _config.reset_options(options)
        traj, state, _path, _custom = episode_setup(
            self.task, options.get("trajectory"), options.get("initial_state"),
            self.np_random, self._k,
        )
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
        self._ref[:] = evaluate(traj, 0.0)
        _observe3d(data.qpos, data.qvel, self._ref, self.params.radius, self._obs, self._aux)
        return self._observation(), self._info()

    def step(self, action):
        if self.trajectory is None:
            raise gym.error.ResetNeeded("Call reset before step.")
        act = np.asarray(action, dtype=np.float64)
        if act.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {act.shape}")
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
        model, data = self.mj_model, self.mj_data
        qpos0, qvel0 = data.qpos.copy(), data.qvel.copy()
        bad_before = self._warning_count()
        data.ctrl[0] = self._torque[0] + self.disturbance_torque[0]
        data.ctrl[1] = self._torque[1] + self.disturbance_torque[1]
        mujoco.mj_step(model, data, self.substeps)
        finite = self._warning_count() == bad_before and bool(
            np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
        )
        if not finite:  # keep the last finite state
            mujoco.mj_resetData(model, data)
            data.qpos[:] = qpos0
            data.qvel[:] = qvel0
            mujoco.mj_forward(model, data)
        self._finite = finite
        self._steps += 1
        self._ref[:] = ref
        _observe3d(data.qpos, data.qvel, self._ref, self.params.radius, self._obs, self._aux)
        reward = -self.control_dt * (
            self.weights[0] * self._aux[AUX_ERR] + self.weights[1] * (ax * ax + ay * ay)
        )
        terminated = not finite
        truncated = self._steps >= self.max_steps
        return self._observation(), float(reward), terminated, truncated, self._info()

    def _warning_count(self) -> int:
        warning = self.mj_data.warning
        return sum(warning[i].number for i in self._bad_warnings)

    def _observation(self) -> np.ndarray:
        return _config.noisy_observation(self._obs, self.observation_noise, self.np_random)

    def _info(self) -> dict[str, Any]:
        aux = self._aux
        data = self.mj_data
        state = self.state
        return {
            "time": self._steps * self.control_dt,
            "q": state[:4],
            "qd": state[4:],
            "position": aux[AUX_X:AUX_Y + 1].copy(),
            "reference": self._ref[:2].copy(),
            "tracking_error": float(aux[AUX_ERR]),
            "torque": self._torque.copy(),
            "nonfinite": not self._finite,
            "heading": float(aux[AUX_HEADING]),
            "axle_tilt": float(aux[AUX_TILT]),
            "slip_speed": float(aux[AUX_SLIP]),
            "yaw_rate": float(aux[AUX_YAW_RATE]),
            "pendulum_tilt": aux[AUX_TILT_FORWARD:AUX_TILT_SIDE + 1].copy(),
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
        return np.array([
            theta, theta + aux[AUX_ANG_X], phi, phi + aux[AUX_ANG_Y],
            dtheta, dtheta + aux[AUX_RATE_X], dphi, dphi + aux[AUX_RATE_Y],
        ])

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
        return self.mj_data.qpos[QPOS_ALPHA:QPOS_BETA + 1].copy()

    def energy(self) -> float:
        """Total mechanical energy (kinetic + gravitational potential) of the robot, J."""
        scratch = getattr(self, "_energy_data", None)
        if scratch is None:
            scratch = self._energy_data = mujoco.MjData(self.mj_model)
        scratch.qpos[:] = self.mj_data.qpos
        scratch.qvel[:] = self.mj_data.qvel
        mujoco.mj_forward(self.mj_model, scratch)
        return float(scratch.energy[0] + scratch.energy[1])

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'.")
            return None
        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self.mj_model, self.height, self.width)
            except Exception as exc:  # the GL backends raise many kinds
                backend = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
                raise RuntimeError(
                    "render_mode='rgb_array' needs an offscreen OpenGL context, and none could "
                    f"be created with MUJOCO_GL={backend}: {exc}. Install EGL (libegl1 and a "
                    "GPU driver or Mesa's EGL, e.g. libegl-mesa0) and set MUJOCO_GL=egl, or "
                    "install OSMesa (libosmesa6) with PyOpenGL and set MUJOCO_GL=osmesa, "
                    "before mujoco is first imported."
                ) from exc
        self.mj_data.mocap_pos[self._target_mocap] = (self._ref[0], self._ref[1], 0.0)
        mujoco.mj_forward(self.mj_model, self._render_data())
        self._renderer.update_scene(self._render_data_cache, camera="track")
        return self._renderer.render().copy()

    def _render_data(self):
        # Render from a copy so drawing never touches the simulation's warm start.
        cache = getattr(self, "_render_data_cache", None)
        if cache is None:
            cache = self._render_data_cache = mujoco.MjData(self.mj_model)
        cache.qpos[:] = self.mj_data.qpos
        cache.qvel[:] = self.mj_data.qvel
        cache.mocap_pos[:] = self.mj_data.mocap_pos
        return cache

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        state.pop("_render_data_cache", None)
        state.pop("_energy_data", None)
        return state
