"""The figures of :mod:`studies.reproduce`: Figs. 4 and 8-19 of the paper and the corrected-model
comparison, one function per figure, each taking the recorded runs."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

import sphere_env
from sphere_env.dynamics import GROUND_SIGNS

from ..common import plotting
from .cases import LQR_PERIODS, PERIODS, V1_STEP_2D, R


def _theta(rec, model="paper"):
    return rec["position"][:, 1] / (GROUND_SIGNS[model][1] * R)


def fig_radius_of_curvature(records):
    """Fig. 4: radius of curvature, eq. (39)."""
    fig, ax = plotting.figure(figsize=(6, 4))
    beta = np.linspace(0.02, math.pi / 2, 400)
    for rate in range(1, 6):
        ax.plot(beta, sphere_env.radius_of_curvature(rate, beta), label=f"dθ/dt = {rate} rad/s")
    ax.set(
        xlabel="pendulum angle β (rad)",
        ylabel="radius of curvature e (m)",
        yscale="log",
        title="Fig. 4: radius of curvature, eq. (39)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def step_plot(records, keys, labels, title):
    """Step responses of theta (rad) on the printed model."""
    fig, ax = plotting.figure(figsize=(6, 4))
    for key, label in zip(keys, labels, strict=True):
        rec = records[key]
        ax.plot(rec["time"], _theta(rec), label=label)
    ax.axhline(1.0, color="k", lw=0.6, ls="--")
    ax.set(xlabel="time (s)", ylabel=f"θ (rad)  [1 rad = {R:g} m]", title=title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def torque_plot(records, keys, labels, title, axis=0):
    """Motor torque tau_x against time."""
    fig, ax = plotting.figure(figsize=(6, 4))
    for key, label in zip(keys, labels, strict=True):
        rec = records[key]
        ax.plot(rec["time"][:-1], rec["torque"][:, axis], label=label)
    ax.set(xlabel="time (s)", ylabel="τx (N m)", title=title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def circle_plot(records, key, title, matched_key=None):
    """Path and tracking error on the circle, from rest and (optionally) started on the path."""
    rec = records[key]
    fig, (a1, a2) = plotting.figure(1, 2, figsize=(10, 4.2))
    a1.plot(rec["reference"][:, 0], rec["reference"][:, 1], "k--", lw=1, label="reference")
    a1.plot(rec["position"][:, 0], rec["position"][:, 1], label="robot")
    a1.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="path")
    a1.legend(loc="upper right")
    a1.grid(alpha=0.3)
    a2.plot(rec["time"], 1e3 * rec["tracking_error"], label="from rest (as the env starts)")
    if matched_key is not None:
        other = records[matched_key]
        a2.plot(
            other["time"],
            1e3 * other["tracking_error"],
            lw=0.9,
            label="started on the path at its velocity",
        )
        a2.legend(fontsize=8, loc="upper right")
    a2.set(xlabel="time (s)", ylabel="tracking error (mm)", yscale="log", title="error |p_ref - p|")
    a2.set_ylim(bottom=1e-3)
    a2.grid(alpha=0.3, which="both")
    fig.suptitle(title)
    return fig


def fig_v1_step(records):
    """The paper's controllers and LQR on the corrected model: a 1 rad step of theta."""
    fig, (a1, a2) = plotting.figure(1, 2, figsize=(11, 4.2))
    for key, label in (
        ("v1_step_pd", "PD, corrected-model linearization"),
        ("v1_step_fuzzy", "PD-fuzzy, corrected-model linearization"),
        ("v1_step_pd_printed", "PD, printed-model linearization"),
    ):
        rec = records[key]
        a1.plot(rec["time"], _theta(rec, "rolling"), label=label)
    for period in LQR_PERIODS:
        rec = records[f"v1_step_lqr_{period:g}"]
        a1.plot(rec["time"], _theta(rec, "rolling"), label=f"LQR, {period:g} s")
        a2.plot(rec["time"], _theta(rec, "rolling"), label=f"LQR, {period:g} s")
    a1.set(
        xlabel="time (s)", ylabel="θ (rad)", title="paper's controllers run away", yscale="symlog"
    )
    a1.legend(fontsize=8, loc="lower left")
    a1.grid(alpha=0.3)
    a2.axhline(1.0, color="k", lw=0.6, ls="--")
    a2.set(xlabel="time (s)", ylabel="θ (rad)", title="LQR (zoom)", xlim=(0, 4))
    a2.legend()
    a2.grid(alpha=0.3)
    fig.suptitle(f"SphereRoll-v1 (corrected model): 1 rad step of θ ({R:g} m)")
    return fig


def fig_v1_step_both_axes(records):
    """LQR on the corrected model: a step in both axes, positions and torques."""
    fig, axes = plotting.figure(1, 3, figsize=(13, 4))
    for ax, period in zip(axes, LQR_PERIODS, strict=True):
        rec = records[f"v1_step2d_lqr_{period:g}"]
        ax.plot(rec["time"], rec["position"][:, 0], label="x")
        ax.plot(rec["time"], rec["position"][:, 1], label="y")
        for v in V1_STEP_2D:
            ax.axhline(v, color="k", lw=0.6, ls="--")
        ax2 = ax.twinx()
        ax2.plot(rec["time"][:-1], rec["torque"][:, 0], "C2", lw=0.7, label="τx")
        ax2.plot(rec["time"][:-1], rec["torque"][:, 1], "C3", lw=0.7, label="τy")
        ax2.set_ylim(-2.6, 2.6)
        ax2.set_ylabel("torque (N m)")
        ax.set(xlabel="time (s)", ylabel="position (m)", title=f"LQR, {period:g} s")
        ax.legend(loc="center right")
        ax2.legend(loc="lower right")
        ax.grid(alpha=0.3)
    fig.suptitle(f"SphereRoll-v1: step to {V1_STEP_2D} m in both axes")
    return fig


def fig_v1_circle(records):
    """The corrected model on the paper circle: paths and errors."""
    fig, (a1, a2) = plotting.figure(1, 2, figsize=(11, 4.5))
    ref = records["v1_circle_lqr_0.1"]["reference"]
    a1.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
    for key, label in (
        ("v1_circle_pd_0.001", "PD 1 ms"),
        ("v1_circle_fuzzy_0.001", "PD-fuzzy 1 ms"),
        ("v1_circle_lqr_0.01", "LQR 0.01 s"),
        ("v1_circle_lqr_0.15", "LQR 0.15 s"),
    ):
        rec = records[key]
        a1.plot(rec["position"][:, 0], rec["position"][:, 1], label=label)
        a2.plot(rec["time"], rec["tracking_error"], label=label)
    a1.set(
        xlabel="x (m)",
        ylabel="y (m)",
        aspect="equal",
        title="paths",
        xlim=(-2.5, 2.5),
        ylim=(-2.5, 2.5),
    )
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.set(xlabel="time (s)", ylabel="tracking error (m)", yscale="log", title="error")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3, which="both")
    fig.suptitle("SphereRoll-v1: the circle (radius 1 m, period 20 s), from rest")
    return fig


def figures() -> list[tuple[str, Callable]]:
    """``(file name, records -> Figure)`` of every figure, in the paper's order."""
    kps, kvs = (0.5, 1.0, 2.0, 4.0), (0.5, 0.8, 1.0, 1.5, 2.0)
    pd = "v0_step_pd_kp1_kv1"
    out = [
        ("fig04_radius_of_curvature.png", fig_radius_of_curvature),
        (
            "fig08_step_kp.png",
            lambda r: step_plot(
                r,
                [f"v0_step_pd_kp{kp:g}_kv1" for kp in kps],
                [f"Kp = {kp:g}" for kp in kps],
                "Fig. 8: PD step responses, Kv = 1 (v0, 1 ms)",
            ),
        ),
        (
            "fig09_step_kv.png",
            lambda r: step_plot(
                r,
                [f"v0_step_pd_kp1_kv{kv:g}" for kv in kvs],
                [f"Kv = {kv:g}" for kv in kvs],
                "Fig. 9: PD step responses, Kp = 1 (v0, 1 ms)",
            ),
        ),
        (
            "fig10_torque_kv0.8.png",
            lambda r: torque_plot(
                r,
                ["v0_step_pd_kp1_kv0.8"],
                ["Kp = 1, Kv = 0.8"],
                "Fig. 10: torque, Kp = 1, Kv = 0.8",
            ),
        ),
        (
            "fig11_torque_kv1.png",
            lambda r: torque_plot(r, [pd], ["Kp = 1, Kv = 1"], "Fig. 11: torque, Kp = 1, Kv = 1"),
        ),
        (
            "fig12_step_pd_vs_fuzzy.png",
            lambda r: step_plot(
                r,
                [pd, "v0_step_fuzzy"],
                ["PD (Kp = Kv = 1)", "PD-fuzzy"],
                "Fig. 12: PD vs PD-fuzzy step response (v0)",
            ),
        ),
        (
            "fig13_torque_fuzzy.png",
            lambda r: torque_plot(
                r,
                ["v0_step_fuzzy", pd],
                ["PD-fuzzy", "PD (Kp = Kv = 1)"],
                "Fig. 13: torque with PD-fuzzy (v0)",
            ),
        ),
    ]
    number = 14
    for name, label in (("pd", "PD type controller"), ("fuzzy", "PD type fuzzy controller")):
        for period in PERIODS:
            title = f"Fig. {number}: {label}, sampling period {period:g} s (SphereRoll-v0)"
            out.append(
                (
                    f"fig{number}_circle_{name}_{period:g}.png",
                    lambda r, n=name, p=period, t=title: circle_plot(
                        r,
                        f"v0_circle_rest_{n}_{p:g}",
                        t,
                        matched_key=f"v0_circle_matched_{n}_{p:g}",
                    ),
                )
            )
            number += 1
    out += [
        ("v1_step.png", fig_v1_step),
        ("v1_step_both_axes_lqr.png", fig_v1_step_both_axes),
        ("v1_circle.png", fig_v1_circle),
    ]
    return out


def make_figures(records: dict, out: Path) -> list[Path]:
    """Write every figure of :func:`figures` into ``out``."""
    return [plotting.save(make(records), out / name) for name, make in figures()]
