"""The validation's tables and figure."""

from __future__ import annotations

from ..common import plotting, reports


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
