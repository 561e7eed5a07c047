"""Open-loop runs of the decoupled models and the 3D robot under the same torques."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sphere_env.analysis import radius_of_curvature
from sphere_env.dynamics import GROUND_SIGNS, ground_velocity
from sphere_env.params import SphereParams
from sphere_env.robot3d import SphereRoll3DEnv
from sphere_env.robot3d.kinematics import QPOS_ALPHA, QPOS_BETA
from sphere_env.rollout import rollout
from sphere_env.sphere_roll import SphereRollEnv
from sphere_env.trajectories import Step

__all__ = ["straight_line_study", "decoupling_study", "turning_radius_study"]

CONTROL_DT = 0.01
HOLD = Step((0.0, 0.0))  # the runs are open loop; the reference is not used
#: Rolling speeds (m/s) of the sweep; 0 means "from rest, driven by DRIVE_TORQUE".
SPEEDS = (0.0, 0.25, 0.5, 1.0)
DRIVE_TORQUE = 0.3  # N m, tau_x of the from-rest rows (as in docs/background/model.md)
TURN_TORQUES = (0.0, 0.02, 0.05, 0.1, 0.2)  # N m, tau_y


def _wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def _decoupled_state(model: str, velocity, radius: float) -> np.ndarray:
    """At the origin, pendulum hanging, rolling with ground ``velocity`` in ``model``'s map."""
    vx, vy = velocity
    gx, gy = GROUND_SIGNS[model]
    dtheta, dphi = vy / (gy * radius), vx / (gx * radius)
    return np.array([0.0, 0.0, 0.0, 0.0, dtheta, dtheta, dphi, dphi])


class TorqueReplay:
    """An open-loop policy: the rows of ``torques`` (N m), one per control step, as actions."""

    def __init__(self, torques: np.ndarray, max_torque: float):
        self.actions = torques / max_torque
        self.step = 0

    def __call__(self, obs) -> np.ndarray:
        action = self.actions[self.step]
        self.step += 1
        return action


def _run(env, state, torques: np.ndarray) -> dict[str, np.ndarray]:
    """Apply ``torques`` (N m, one row per control step); record the ground motion."""
    is_3d = isinstance(env, SphereRoll3DEnv)
    rec = rollout(
        env,
        TorqueReplay(torques, env.params.max_torque),
        seed=0,
        options={"trajectory": HOLD, "initial_state": state},
        max_steps=len(torques),
        info_keys=("slip_speed", "heading", "axle_tilt", "qvel", "qpos") if is_3d else (),
        attributes=("energy",) if is_3d else (),
    )
    if rec["terminated"]:
        raise RuntimeError(f"{type(env).__name__} stopped being finite")
    q = rec["q"][1:]
    out = {
        "position": rec["position"][1:],
        "pendulum": np.stack([q[:, 1] - q[:, 0], q[:, 3] - q[:, 2]], axis=1),
    }
    if is_3d:
        hinges = rec["qpos"][:, QPOS_ALPHA : QPOS_BETA + 1]
        work = 0.0
        for k, tau in enumerate(rec["torque"]):
            work += float(tau @ (hinges[k + 1] - hinges[k]))
        out.update(
            velocity=rec["qvel"][1:, :2],
            slip=rec["slip_speed"][1:],
            heading=rec["heading"][1:],
            tilt=rec["axle_tilt"][1:],
            energy_residual=np.array(rec["energy"][-1] - rec["energy"][0] - work),
            work=np.array(work),
        )
    else:
        states = np.concatenate([rec["q"][1:], rec["qd"][1:]], axis=1)
        out["velocity"] = np.array([ground_velocity(x, env.params, env.model) for x in states])
    return out


def _envs(params: SphereParams, seconds: float):
    kwargs = {"task": HOLD, "control_dt": CONTROL_DT, "episode_time": seconds, "params": params}
    return (
        SphereRoll3DEnv(**kwargs),
        SphereRollEnv(model="rolling", **kwargs),
        SphereRollEnv(model="paper", **kwargs),
    )


def straight_line_study(params: SphereParams | None = None, seconds: float = 5.0):
    """One torque from rest (constant 0.3 N m or 0.75 sin(pi t) N m), either axis."""
    params = params or SphereParams()
    env3, env1, env0 = _envs(params, seconds)
    steps = round(seconds / CONTROL_DT)
    t = np.arange(steps) * CONTROL_DT
    rows = []
    for axis, name in ((0, "tau_x"), (1, "tau_y")):
        for kind, signal in (
            ("constant 0.3 N m", np.full(steps, 0.3)),
            ("0.75 sin(pi t) N m", 0.75 * np.sin(math.pi * t)),
        ):
            torques = np.zeros((steps, 2))
            torques[:, axis] = signal
            rest = np.zeros(8)
            r3, r1, r0 = (_run(env, rest, torques) for env in (env3, env1, env0))
            rows.append(
                {
                    "torque": f"{name} {kind}",
                    "distance_m": float(np.abs(r3["position"][-1]).max()),
                    "v1_position_err_m": float(np.abs(r1["position"] - r3["position"]).max()),
                    "v1_angle_err_rad": float(np.abs(r1["pendulum"] - r3["pendulum"]).max()),
                    "v0_position_err_m": float(np.abs(r0["position"] - r3["position"]).max()),
                    "v0_angle_err_rad": float(np.abs(r0["pendulum"] - r3["pendulum"]).max()),
                    "max_slip_m_s": float(r3["slip"].max()),
                    "energy_residual_rel": float(abs(r3["energy_residual"]) / abs(r3["work"])),
                }
            )
    return rows


def decoupling_study(
    params: SphereParams | None = None,
    seconds: float = 3.0,
    speeds: Sequence[float] = SPEEDS,
    turn_torques: Sequence[float] = TURN_TORQUES,
):
    """Rolling along +y at each speed (or driven from rest) with a constant turning torque."""
    params = params or SphereParams()
    env3, env1, env0 = _envs(params, seconds)
    steps = round(seconds / CONTROL_DT)
    rows, paths = [], {}
    for speed in speeds:
        for tau_y in turn_torques:
            torques = np.zeros((steps, 2))
            torques[:, 1] = tau_y
            if speed == 0.0:
                torques[:, 0] = DRIVE_TORQUE
            velocity = (0.0, speed)
            runs = {
                "3d": _run(env3, _decoupled_state("rolling", velocity, params.radius), torques),
                "v1": _run(env1, _decoupled_state("rolling", velocity, params.radius), torques),
                "v0": _run(env0, _decoupled_state("paper", velocity, params.radius), torques),
            }
            r3 = runs["3d"]
            end3, vel3 = r3["position"][-1], r3["velocity"][-1]
            row = {
                "start": "rest, tau_x 0.3 N m" if speed == 0.0 else f"{speed:g} m/s",
                "tau_y_Nm": tau_y,
                "speed_3d_m_s": float(np.hypot(*vel3)),
                "x_3d_m": float(end3[0]),
                "y_3d_m": float(end3[1]),
                "heading_3d_deg": math.degrees(float(r3["heading"][-1])),
                "max_axle_tilt_deg": math.degrees(float(np.abs(r3["tilt"]).max())),
                "max_slip_m_s": float(r3["slip"].max()),
            }
            for name in ("v1", "v0"):
                r = runs[name]
                row[f"{name}_position_err_m"] = float(np.hypot(*(r["position"][-1] - end3)))
                direction = math.atan2(vel3[1], vel3[0])
                vel = r["velocity"][-1]
                row[f"{name}_heading_err_deg"] = math.degrees(
                    float(_wrap(math.atan2(vel[1], vel[0]) - direction))
                )
            rows.append(row)
            paths[(speed, tau_y)] = {k: v["position"] for k, v in runs.items()}
    return rows, paths


def turning_radius_study(
    params: SphereParams | None = None,
    rates: Sequence[float] = (2.0, 4.0),
    tilts: Sequence[float] = (0.1, 0.3, 0.6),
    seconds: float = 10.0,
    control_dt: float = 0.005,
):
    """Steady turns: roll at ``rate`` and hold the pendulum tilted sideways by ``tilt``.

    ``tau_x = 0``; ``tau_y`` is a PD law (gravity feed-forward ``mp g l sin(tilt)`` plus
    ``5 N m/rad`` on the tilt error, ``0.3 N m s`` on the hinge rate) on the pendulum's
    sideways angle from the vertical in the heading frame (``info["pendulum_tilt"][1]``).
    The radius is measured over the second half as distance travelled / change of the
    direction of travel, and compared with eq. (39) at the measured speed and held tilt.
    """
    params = params or SphereParams()
    mgl = params.pendulum_mass * params.gravity * params.pendulum_length
    env = SphereRoll3DEnv(task=HOLD, control_dt=control_dt, episode_time=seconds, params=params)
    rows = []
    steps = round(seconds / control_dt)
    for rate in rates:
        for tilt in tilts:
            _, info = env.reset(
                options={"trajectory": HOLD, "initial_state": [0, 0, 0, 0, rate, rate, 0, 0]}
            )
            vel, side, hinge, axle = [], [], [], []
            for _ in range(steps):
                tau = mgl * math.sin(tilt) + 5.0 * (tilt - info["pendulum_tilt"][1])
                tau -= 0.3 * info["qvel"][7]
                _, _, terminated, _, info = env.step(np.array([0.0, tau / params.max_torque]))
                if terminated:
                    raise RuntimeError("the turning run stopped being finite")
                vel.append(info["qvel"][:2])
                side.append(info["pendulum_tilt"][1])
                hinge.append(info["qpos"][8])
                axle.append(info["axle_tilt"])
            half = steps // 2
            v = np.array(vel[half:])
            speed = np.hypot(v[:, 0], v[:, 1])
            turned = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
            radius = speed.sum() * control_dt / (turned[-1] - turned[0])
            held = float(np.mean(side[half:]))
            predicted = float(radius_of_curvature(speed.mean() / params.radius, held, params))
            rows.append(
                {
                    "rate_rad_s": rate,
                    "tilt_target_rad": tilt,
                    "tilt_held_rad": held,
                    "hinge_beta_rad": float(np.mean(hinge[half:])),
                    "axle_tilt_rad": float(np.mean(axle[half:])),
                    "speed_m_s": float(speed.mean()),
                    "radius_3d_m": float(radius),
                    "radius_eq39_m": predicted,
                    "ratio": float(radius / predicted),
                    "radius_eq39_hinge_m": float(
                        radius_of_curvature(
                            speed.mean() / params.radius, np.mean(hinge[half:]), params
                        )
                    ),
                }
            )
    return rows
