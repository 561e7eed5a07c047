"""MJCF of the 3D robot, generated from :class:`~sphere_env.params.SphereParams`.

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
- contact tuned for rolling without slip (:data:`CONTACT`), integrated with RK4.
"""

from __future__ import annotations

import mujoco

from ..checks import positive_time
from ..params import SphereParams, as_params

__all__ = ["CONTACT", "PENDULUM_AXIAL_INERTIA_RATIO", "build_mjcf", "build_model"]

#: Contact and solver settings that give rolling without slip (``docs/background/model.md``).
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
    dt = positive_time(physics_dt, "physics_dt")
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
  <option timestep="{dt!r}" integrator="RK4" gravity="0 0 {-p.gravity!r}" cone="{c["cone"]}"
          impratio="{c["impratio"]}" noslip_iterations="{c["noslip_iterations"]}">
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
