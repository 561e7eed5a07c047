"""How accurate is the decoupled model? SphereRoll-v0 and -v1 against the 3D MuJoCo robot.

Run ``python -m studies.validate --out DIR`` (default ``runs/validation``; the docs' figures
are ``--out docs/validation``). It writes

- ``straight_line.csv``: one-torque runs from rest (the validation tests' cases): largest
  position and pendulum-angle differences of v1 and v0 from the 3D robot, slip and energy
  balance of the 3D run;
- ``decoupling.csv``: the sweep of rolling speed and turning torque: position and heading
  error of v1 and v0 after ``--time`` s, and the 3D robot's turn;
- ``turning_radius.csv``: steady turns with the pendulum held tilted sideways, measured
  radius against eq. (39);
- ``controllers.csv``: the classical baselines on the model they were designed on and on the
  3D robot;
- ``validation.md``: all three as markdown tables, and ``decoupling.png``: the figure.

Every run applies the same torques to all three models, held over 10 ms control periods, and
starts them from the same ground position and velocity (each decoupled model through its own
mapping: ``x = -R phi, y = R theta`` for v1, ``x = R phi, y = -R theta`` for v0).
Needs the ``[mujoco]`` and ``[plot]`` extras.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence

import numpy as np

import baselines
from sphere_env.analysis import radius_of_curvature
from sphere_env.cli import HelpFormatter
from sphere_env.dynamics import GROUND_SIGNS, ground_velocity
from sphere_env.params import SphereParams
from sphere_env.robot3d import SphereRoll3DEnv
from sphere_env.sphere_roll import SphereRollEnv
from sphere_env.trajectories import PAPER_CIRCLE, Step

from . import plotting, reports

__all__ = ["straight_line_study", "decoupling_study", "turning_radius_study", "main"]

CONTROL_DT = 0.01
HOLD = Step((0.0, 0.0))  # the runs are open loop; the reference is not used
#: Rolling speeds (m/s) of the sweep; 0 means "from rest, driven by DRIVE_TORQUE".
SPEEDS = (0.0, 0.25, 0.5, 1.0)
DRIVE_TORQUE = 0.3  # N m, tau_x of the from-rest rows (as in docs/model.md)
TURN_TORQUES = (0.0, 0.02, 0.05, 0.1, 0.2)  # N m, tau_y


def _wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def _decoupled_state(model: str, velocity, radius: float) -> np.ndarray:
    """At the origin, pendulum hanging, rolling with ground ``velocity`` in ``model``'s map."""
    vx, vy = velocity
    gx, gy = GROUND_SIGNS[model]
    dtheta, dphi = vy / (gy * radius), vx / (gx * radius)
    return np.array([0.0, 0.0, 0.0, 0.0, dtheta, dtheta, dphi, dphi])


def _run(env, state, torques: np.ndarray) -> dict[str, np.ndarray]:
    """Apply ``torques`` (N m, one row per control step); record the ground motion."""
    env.reset(seed=0, options={"trajectory": HOLD, "initial_state": state})
    max_torque = env.params.max_torque
    pos, vel, pend, slip, heading, tilt = [], [], [], [], [], []
    is_3d = isinstance(env, SphereRoll3DEnv)
    energy0 = env.energy() if is_3d else 0.0
    work = 0.0
    for tau in torques:
        hinges = env.hinge_angles() if is_3d else None
        _, _, terminated, _, info = env.step(tau / max_torque)
        if terminated:
            raise RuntimeError(f"{type(env).__name__} stopped being finite")
        if is_3d:
            work += float(info["torque"] @ (env.hinge_angles() - hinges))
            slip.append(info["slip_speed"])
            heading.append(info["heading"])
            tilt.append(info["axle_tilt"])
        pos.append(info["position"])
        if is_3d:
            vel.append(info["qvel"][:2])
        else:
            state = np.concatenate([info["q"], info["qd"]])
            vel.append(ground_velocity(state, env.params, env.model))
        q = info["q"]
        pend.append((q[1] - q[0], q[3] - q[2]))
    out = {"position": np.array(pos), "velocity": np.array(vel), "pendulum": np.array(pend)}
    if is_3d:
        out.update(
            slip=np.array(slip),
            heading=np.array(heading),
            tilt=np.array(tilt),
            energy_residual=np.array(env.energy() - energy0 - work),
            work=np.array(work),
        )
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


def controller_study(params: SphereParams | None = None, pretrained_dir=None):
    """The baselines on their design model and on the 3D robot (closed loop).

    Each classical controller runs on the decoupled env of the model it was designed on, on
    SphereRoll-v1, on SphereRoll3D-v0 (ground frame) and SphereRoll3D-v1 (heading frame),
    through ``baselines.rollout``, on two paths that use both axes: a diagonal step to
    (0.2, 0.2) m (10 s) and the paper's circle (radius 1 m, period 20 s, started at rest on it).
    The 3D path follower and the PPO agent trained on SphereRoll3D-v1 (at its own control
    period, its action held over the steps of this study's) run on SphereRoll3D-v1 only.
    """
    params = params or SphereParams()
    everywhere = ("design", "v1", "3d", "3d_v1")
    controllers = [
        (
            "LQR (rolling model)",
            "rolling",
            everywhere,
            lambda: baselines.LQR(control_dt=CONTROL_DT, params=params),
        ),
        (
            "computed-torque PD (printed model)",
            "paper",
            everywhere,
            lambda: baselines.ComputedTorquePD(params=params, model="paper"),
        ),
        (
            "fuzzy PD (printed model)",
            "paper",
            everywhere,
            lambda: baselines.FuzzyPD(params=params, model="paper"),
        ),
        (
            "path follower (3D)",
            None,
            ("3d_v1",),
            lambda: baselines.PathFollower3D(control_dt=CONTROL_DT, params=params),
        ),
    ]
    agent = _agent_3d(pretrained_dir)
    if agent is not None:
        controllers.append(("PPO fine-tuned on SphereRoll3D-v1", None, ("3d_v1",), lambda: agent))
    tasks = [
        ("step to (0.2, 0.2) m, 10 s", Step((0.2, 0.2)), 10.0),
        ("circle r 1 m, T 20 s", PAPER_CIRCLE, 20.0),
    ]
    rows = []
    for label, model, where, make in controllers:
        for task_label, task, seconds in tasks:
            row = {"controller": label, "task": task_label}
            kwargs = {
                "task": task,
                "control_dt": CONTROL_DT,
                "episode_time": seconds,
                "params": params,
            }
            for name in everywhere:
                if name not in where:
                    row[f"{name}_rms_m"] = row[f"{name}_final_m"] = row[f"{name}_end"] = "-"
                    continue
                policy = make()
                hold = max(1, round(getattr(policy, "control_dt", CONTROL_DT) / CONTROL_DT))
                rec = baselines.rollout(_study_env(name, model, kwargs), policy, seed=0, hold=hold)
                metrics = baselines.tracking_metrics(rec["position"], rec["reference"])
                row[f"{name}_rms_m"] = metrics["rms_error"]
                row[f"{name}_final_m"] = float(rec["tracking_error"][-1])
                row[f"{name}_end"] = (
                    f"unstable, ended at {rec['time'][-1]:.2f} s"
                    if bool(rec["nonfinite"])
                    else "ran to the end"
                )
            rows.append(row)
    return rows


def _study_env(name: str, model: str | None, kwargs: dict):
    if name == "design":
        return SphereRollEnv(model=model, **kwargs)
    if name == "v1":
        return SphereRollEnv(model="rolling", **kwargs)
    return SphereRoll3DEnv(frame="heading" if name == "3d_v1" else "ground", **kwargs)


def _agent_3d(pretrained_dir=None):
    """The shipped PPO agent of SphereRoll3D-v1 (at 0.1 s), or None."""
    from agents.pretrained import find_pretrained  # the agents' extra, imported when needed

    return find_pretrained("ppo", "SphereRoll3D-v1", directory=pretrained_dir)


def markdown_table(rows: list[dict], columns: dict[str, str]) -> str:
    """A markdown table of ``rows`` with ``columns`` mapping keys to headers."""
    return reports.markdown_table(
        rows,
        columns,
        lambda key, value: f"{value:.4f}" if key == "ratio" else reports.fmt_sig(value),
    )


STRAIGHT_COLUMNS = {
    "torque": "torque (from rest, 5 s)",
    "distance_m": "distance (m)",
    "v1_position_err_m": "v1 position err (m)",
    "v1_angle_err_rad": "v1 pendulum err (rad)",
    "v0_position_err_m": "v0 position err (m)",
    "v0_angle_err_rad": "v0 pendulum err (rad)",
    "max_slip_m_s": "3D slip (m/s)",
    "energy_residual_rel": "3D energy residual / work",
}
DECOUPLING_COLUMNS = {
    "start": "start",
    "tau_y_Nm": "tau_y (N m)",
    "speed_3d_m_s": "3D speed (m/s)",
    "heading_3d_deg": "3D axle heading (deg)",
    "max_axle_tilt_deg": "3D max axle tilt (deg)",
    "v1_position_err_m": "v1 position err (m)",
    "v1_heading_err_deg": "v1 heading err (deg)",
    "v0_position_err_m": "v0 position err (m)",
    "v0_heading_err_deg": "v0 heading err (deg)",
}
CONTROLLER_COLUMNS = {
    "controller": "controller",
    "task": "task",
    "design_rms_m": "RMS error, design model (m)",
    "v1_rms_m": "RMS error, v1 (m)",
    "3d_rms_m": "RMS error, 3D-v0 (m)",
    "3d_v1_rms_m": "RMS error, 3D-v1 (m)",
    "design_final_m": "final error, design model (m)",
    "3d_final_m": "final error, 3D-v0 (m)",
    "3d_v1_final_m": "final error, 3D-v1 (m)",
    "3d_end": "3D-v0 run",
    "3d_v1_end": "3D-v1 run",
}
TURNING_COLUMNS = {
    "rate_rad_s": "rate (rad/s)",
    "tilt_held_rad": "pendulum tilt from vertical (rad)",
    "hinge_beta_rad": "hinge beta (rad)",
    "speed_m_s": "speed (m/s)",
    "radius_3d_m": "3D radius (m)",
    "radius_eq39_m": "eq. (39) radius (m)",
    "ratio": "3D / eq. (39)",
    "radius_eq39_hinge_m": "eq. (39) with hinge beta (m)",
}


def plot(decoupling_rows, paths, path: str, seconds: float) -> None:
    """The figure: errors against turning torque per speed, and example paths."""
    fig, axes = plotting.figure(1, 3, figsize=(15, 4.4))
    starts = list(dict.fromkeys(r["start"] for r in decoupling_rows))
    colors = plotting.cycle_colors()
    for i, label in enumerate(starts):
        rows = [r for r in decoupling_rows if r["start"] == label]
        tau = [r["tau_y_Nm"] for r in rows]
        for name, style in (("v1", "-o"), ("v0", "--x")):
            axes[0].plot(
                tau,
                [max(r[f"{name}_position_err_m"], 1e-7) for r in rows],
                style,
                color=colors[i],
                label=f"{name}, {label}",
            )
            axes[1].plot(
                tau, [abs(r[f"{name}_heading_err_deg"]) for r in rows], style, color=colors[i]
            )
    axes[0].set_yscale("log")
    axes[0].set_xlabel("turning torque tau_y (N m)")
    axes[0].set_ylabel(f"position error after {seconds:g} s (m)")
    axes[0].set_title("decoupled model vs 3D: position")
    axes[0].legend(fontsize=7, ncol=2)
    axes[1].set_xlabel("turning torque tau_y (N m)")
    axes[1].set_ylabel(f"|heading error| after {seconds:g} s (deg)")
    axes[1].set_title("decoupled model vs 3D: direction of travel")
    key = (0.0, 0.1) if (0.0, 0.1) in paths else next(iter(paths))
    for name, style in (("3d", "-k"), ("v1", "-b"), ("v0", "--r")):
        xy = paths[key][name]
        axes[2].plot(xy[:, 0], xy[:, 1], style, label=name)
    axes[2].set_aspect("equal", adjustable="datalim")
    axes[2].set_xlabel("x (m)")
    axes[2].set_ylabel("y (m)")
    start = "from rest, tau_x = 0.3 N m" if key[0] == 0.0 else f"{key[0]:g} m/s"
    axes[2].set_title(f"paths, {start}, tau_y = {key[1]:g} N m")
    axes[2].legend()
    for ax in axes:
        ax.grid(True, alpha=0.3)
    plotting.save(fig, path)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m studies.validate",
        description=__doc__,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--out",
        default=os.path.join("runs", "validation"),
        help="output directory",
    )
    parser.add_argument(
        "--time", type=float, default=3.0, help="duration of the decoupling runs, s"
    )
    args = parser.parse_args(argv)
    if not (math.isfinite(args.time) and 0.0 < args.time <= 60.0):
        parser.error(f"--time must be in (0, 60] s, got {args.time}")
    os.makedirs(args.out, exist_ok=True)

    # A run-away controller can make MuJoCo warn "the simulation is unstable" (the env then
    # terminates the episode); keep such notices out of stderr and MUJOCO_LOG.TXT here.
    import mujoco

    notices: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(notices.append)
    try:
        return _study(args)
    finally:
        mujoco.set_mju_user_warning(previous)


def _study(args) -> int:
    straight = straight_line_study()
    decoupling, paths = decoupling_study(seconds=args.time)
    turning = turning_radius_study()
    controllers = controller_study()
    for name, rows in (
        ("straight_line", straight),
        ("decoupling", decoupling),
        ("turning_radius", turning),
        ("controllers", controllers),
    ):
        reports.write_csv(os.path.join(args.out, f"{name}.csv"), rows)
    plot(decoupling, paths, os.path.join(args.out, "decoupling.png"), args.time)
    text = (
        "\n\n".join(
            [
                "# Decoupled models against the 3D MuJoCo robot",
                "Generated by `python -m studies.validate`. Same torques for all three models, "
                "held over 10 ms; same start on the ground.",
                "## Straight-line driving (one torque, from rest, 5 s; largest differences)",
                markdown_table(straight, STRAIGHT_COLUMNS),
                f"## Turning torque on a rolling robot (after {args.time:g} s; rolling along +y)",
                markdown_table(decoupling, DECOUPLING_COLUMNS),
                "## Steady turns with the pendulum tilted sideways, against eq. (39)",
                markdown_table(turning, TURNING_COLUMNS),
                "## Classical controllers on their design model and on the 3D robot",
                markdown_table(controllers, CONTROLLER_COLUMNS),
            ]
        )
        + "\n"
    )
    with open(os.path.join(args.out, "validation.md"), "w") as handle:
        handle.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
