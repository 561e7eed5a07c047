"""Kinematics of the 3D robot: decoupled state to MuJoCo's, and MuJoCo's to the observation."""

from __future__ import annotations

import math

import numba
import numpy as np

from ..checks import positive
from ..episode import check_initial_state
from ..observation_reward import observe_and_reward
from ..params import SphereParams, as_params

__all__ = ["state_to_mujoco", "observe3d"]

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
    s = check_initial_state(state)
    if height is not None:
        height = positive(height, "height")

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


@numba.njit(cache=True, inline="always")
def _tilts(ux, uy, uz, dux, duy, duz):
    """``(a_x, a_y, da_x/dt, da_y/dt)`` of a unit vector ``u = R_x(a_x) R_y(a_y) (0, 0, -1)``
    and its rate ``du``: ``a_x = atan2(u_y, -u_z)``, ``a_y = atan2(-u_x, |(u_y, u_z)|)``."""
    rho2 = uy * uy + uz * uz
    rho = math.sqrt(rho2)
    if rho < 1e-12:
        rho = 1e-12
        rho2 = 1e-24
    rate_x = (-uz * duy + uy * duz) / rho2
    rate_y = -dux * rho + ux * (uy * duy + uz * duz) / rho
    return math.atan2(uy, -uz), math.atan2(-ux, rho), rate_x, rate_y


@numba.njit(cache=True)
def observe3d(qpos, qvel, ref, radius, act_sq, weights, dt, obs, aux, heading_frame=False):
    """Write the observation and the 3D extras ``aux`` from ``qpos``, ``qvel``; return the reward.

    ``ref``, ``act_sq``, ``weights`` and ``dt`` as in
    :func:`sphere_env.observation_reward.observe_and_reward`;
    ``aux`` takes the columns ``AUX_*`` of this module. ``heading_frame``: the observation's
    vectors (errors, reference acceleration, velocity) and pendulum angles and rates in the
    robot's heading frame (x' along the axle's ground projection, y' the rolling direction)
    instead of the ground frame; the reward and ``aux`` are the same either way.
    """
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
    ang_x, ang_y, rate_x, rate_y = _tilts(ux, uy, uz, dux, duy, duz)
    px, py, pz = qpos[0], qpos[1], qpos[2]
    vx, vy = qvel[0], qvel[1]
    heading = math.atan2(r10, r00)
    ch, sh = math.cos(heading), math.sin(heading)
    # pendulum direction in the heading frame and its rate: the frame turns at the heading
    # rate, d(heading)/dt from d(axle)/dt = omega x axle
    hx = ch * ux + sh * uy
    hy = -sh * ux + ch * uy
    if heading_frame:
        dr00 = wy * r20 - wz * r10
        dr10 = wz * r00 - wx * r20
        flat = r00 * r00 + r10 * r10
        heading_rate = (r00 * dr10 - r10 * dr00) / flat if flat > 1e-12 else 0.0
        dhx = ch * dux + sh * duy + heading_rate * hy
        dhy = -sh * dux + ch * duy - heading_rate * hx
        obs_ang_x, obs_ang_y, obs_rate_x, obs_rate_y = _tilts(hx, hy, uz, dhx, dhy, duz)
        local = np.empty(6)
        for j in range(3):  # position, velocity, acceleration of the reference
            local[2 * j] = ch * ref[2 * j] + sh * ref[2 * j + 1]
            local[2 * j + 1] = -sh * ref[2 * j] + ch * ref[2 * j + 1]
        error, reward = observe_and_reward(
            local,
            ch * px + sh * py,
            -sh * px + ch * py,
            ch * vx + sh * vy,
            -sh * vx + ch * vy,
            obs_ang_x,
            obs_ang_y,
            obs_rate_x,
            obs_rate_y,
            act_sq,
            weights,
            dt,
            obs,
        )
    else:
        error, reward = observe_and_reward(
            ref, px, py, vx, vy, ang_x, ang_y, rate_x, rate_y, act_sq, weights, dt, obs
        )
    aux[0] = px
    aux[1] = py
    aux[2] = error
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
    aux[12] = math.atan2(hy, -uz)
    aux[13] = math.atan2(-hx, math.sqrt(hy * hy + uz * uz))
    aux[14] = wz
    return reward
