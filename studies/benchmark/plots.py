"""The plots of :mod:`studies.benchmark`, one function per figure."""

from __future__ import annotations

import zlib
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import registry

from sphere_env.rollout import rollout
from sphere_env.trajectories import Step

from ..common import plotting
from ..common.episodes import has_vector
from ..common.policies import make_policy
from ..limit import references
from .config import Config

# By name, so that a new policy does not recolor the others.
POLICY_COLORS = {
    "CT-paper": "C0",
    "CT-tuned": "C1",
    "FuzzyPD": "C2",
    "LQR": "C3",
    "LQR-tuned": "C6",
    "MPC": "C7",
    "Follower3D": "C9",
    "LQR-circle": "y",
    "PPO": "C4",
    "SAC": "C5",
    "TQC": "navy",
    "TQC-SBX": "teal",
    "PPO-3D": "m",
    "PPO-3D-tilt": "C8",
    "RPPO-3D-tilt": "c",
}


# The user's own policies: colors no built-in policy has, picked by a stable hash of the name
# (crc32, unlike hash(), is the same in every run).
USER_COLORS = ("olive", "saddlebrown", "darkgoldenrod", "slategray", "crimson", "teal")


def _color(name: str) -> str:
    if name in POLICY_COLORS:
        return POLICY_COLORS[name]
    return USER_COLORS[zlib.crc32(name.encode()) % len(USER_COLORS)]


def _legend(policies, reference: bool = True) -> list:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=_color(p), label=p) for p in policies]
    return [Line2D([], [], color="k", ls="--", label="reference")] * reference + handles


def plot_all(out: Path, cfg: Config, summary, traces) -> None:
    """``paths.png``, ``step_responses.png`` and ``errors.png`` in ``out``."""
    for name, make in (
        ("paths.png", plot_paths),
        ("step_responses.png", plot_step_responses),
        ("errors.png", plot_errors),
        ("optimal.png", plot_optimal),
    ):
        fig = make(cfg, summary, traces)
        if fig is not None:
            fig.savefig(out / name, dpi=90)


def plot_paths(cfg: Config, summary, traces):
    """Paths on the paper circle: the whole lap (top) and the start from rest (bottom)."""
    panels = sorted({(e, dt) for (e, dt, _) in traces if dt >= 0.01}) or sorted(
        {(e, dt) for (e, dt, _) in traces}
    )
    if not panels:
        return None
    fig, axes = plotting.figure(2, len(panels), figsize=(3.3 * len(panels), 6.6), squeeze=False)
    views = (((-1.4, 1.4), (-1.4, 1.4)), ((0.8, 1.15), (-0.1, 0.45)))
    for col, (env_id, dt) in enumerate(panels):
        runs = [(name, rec) for (e, d, name), rec in traces.items() if (e, d) == (env_id, dt)]
        for row, (xlim, ylim) in enumerate(views):
            ax = axes[row][col]
            ax.plot(*runs[0][1]["reference"].T, "k--", lw=1.0)
            for name, rec in runs:
                if np.max(np.abs(rec["position"])) < 3:
                    ax.plot(*rec["position"].T, lw=1, color=_color(name))
            ax.set(xlim=xlim, ylim=ylim, aspect="equal")
            ax.tick_params(labelsize=7)
        axes[0][col].set_title(f"{env_id}, dt {dt:g} s", fontsize=8)
        axes[1][col].set_xlabel("x (m)", fontsize=8)
    axes[0][0].set_ylabel("y (m), whole lap", fontsize=8)
    axes[1][0].set_ylabel("y (m), first seconds", fontsize=8)
    legend = _legend(cfg.policies)
    fig.legend(handles=legend, loc="upper center", ncol=len(legend), fontsize=8)
    fig.suptitle(
        "Paper circle from rest (r 1 m, 20 s); runs that diverge are not drawn", fontsize=9, y=0.93
    )
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    return fig


def plot_step_responses(cfg: Config, summary, traces):
    """0.2 m (1 rad) step responses, one panel per env with a native vector env."""
    envs = [e for e in cfg.envs if e in registry and has_vector(e)]
    dts = [dt for dt in cfg.control_dts if dt >= 0.01] or list(cfg.control_dts)
    if not (envs and dts):
        return None
    fig, axes = plotting.figure(1, len(envs), figsize=(5 * len(envs), 3.8), squeeze=False)
    for ax, env_id in zip(axes[0], envs, strict=True):
        env = gym.make(env_id, task=Step((0.2, 0.0)), control_dt=dts[0])
        for name in cfg.policies:
            policy = make_policy(
                name, env_id, dts[0], pretrained_dir=cfg.pretrained_dir, custom=cfg.custom
            )
            if policy is None:
                continue
            rec = rollout(env, policy, seed=0)
            x = rec["position"][:, 0]
            if np.max(np.abs(x)) < 1:
                ax.plot(rec["time"], x / 0.2, lw=1, color=_color(name))
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_title(f"{env_id}, dt {dts[0]:g} s, 0.2 m step", fontsize=9)
        ax.set(xlabel="t (s)", ylim=(-0.2, 1.5))
    axes[0][0].set_ylabel("distance / 0.2 m")
    legend = _legend(cfg.policies, reference=False)
    fig.legend(handles=legend, loc="upper center", ncol=len(legend) + 1, fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    return fig


def plot_errors(cfg: Config, summary, traces):
    """Bar chart: mean RMS on the paper circle per condition, one row per env."""
    conds = [s for s in summary if s["task"] == "paper_circle"]
    bar_envs = [e for e in cfg.envs if any(s["env"] == e for s in conds)]
    if not (conds and bar_envs):
        return None
    names = [p for p in cfg.policies if any(s["policy"] == p for s in conds)]
    value = {
        (s["env"], s["control_dt"], s["condition"], s["policy"]): s["rms_error_mean"] for s in conds
    }
    groups = {
        e: sorted(
            {(s["control_dt"], s["condition"]) for s in conds if s["env"] == e},
            key=lambda k: (k[0], k[1] != "nominal", k[1]),
        )
        for e in bar_envs
    }
    widest = max(len(g) for g in groups.values())
    fig, axes = plotting.figure(
        len(bar_envs), 1, squeeze=False, figsize=(max(7, 0.75 * widest + 2), 2.6 * len(bar_envs))
    )
    width = 0.8 / len(names)
    for ax, env_id in zip(axes[:, 0], bar_envs, strict=True):
        labels = groups[env_id]
        for k, name in enumerate(names):
            vals = [1000 * min(value.get((env_id, dt, c, name), np.nan), 10.0) for dt, c in labels]
            ax.bar(
                np.arange(len(labels)) + k * width,
                vals,
                width,
                color=_color(name),
                label=name,
            )
        ax.set_xticks(np.arange(len(labels)) + 0.4 - width / 2)
        ax.set_xticklabels([f"{dt:g} s\n{c}" for dt, c in labels], fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel("RMS, mm", fontsize=8)
        ax.set_title(env_id, fontsize=9)
    axes[0][0].legend(fontsize=7, ncol=len(names))
    fig.suptitle(
        "Paper circle: RMS tracking error per condition (log scale, capped at 10 m)", fontsize=9
    )
    fig.tight_layout()
    return fig


def plot_optimal(cfg: Config, summary, traces, seconds: float = 4.0):
    """The paper circle's first seconds: the optimal open-loop tracking against the best policy
    (error and both torques), one column per (env, period) with a reference."""
    refs = references.load(cfg.optimal_file)
    panels = []
    for env_id, dt in sorted({(e, d) for (e, d, _) in traces}):
        ref = references.lookup(refs, env_id, dt, "paper_circle", 0)
        runs = {n: r for (e, d, n), r in traces.items() if (e, d) == (env_id, dt)}
        if ref is None or not runs or "torque" not in ref:
            continue
        rms = {
            n: np.sqrt(np.mean(np.sum((r["position"] - r["reference"]) ** 2, 1)))
            for n, r in runs.items()
        }
        panels.append((env_id, dt, ref, min(rms, key=rms.get), runs))
    if not panels:
        return None
    fig, axes = plotting.figure(3, len(panels), figsize=(3.4 * len(panels), 7.0), squeeze=False)
    for col, (env_id, dt, ref, best, runs) in enumerate(panels):
        n = int(round(seconds / dt))
        t = np.arange(n + 1) * dt
        opt_err = np.linalg.norm(np.array(ref["position"]) - np.array(ref["reference"]), axis=1)
        rec = runs[best]
        pol_err = np.linalg.norm(rec["position"] - rec["reference"], axis=1)
        ax = axes[0][col]
        ax.plot(t, 1000 * opt_err[: n + 1], "k", lw=1.2, label="optimal")
        ax.plot(t, 1000 * pol_err[: n + 1], color=_color(best), lw=1, label=best)
        ax.set_title(f"{env_id}, dt {dt:g} s", fontsize=8)
        ax.legend(fontsize=7)
        for row, axis_name in ((1, "tau_x"), (2, "tau_y")):
            ax = axes[row][col]
            col_idx = row - 1
            ax.step(t[:-1], np.array(ref["torque"])[:n, col_idx], "k", where="post", lw=1.2)
            ax.step(t[:-1], rec["torque"][:n, col_idx], color=_color(best), where="post", lw=1)
            ax.set_ylim(-2.7, 2.7)
            ax.set_ylabel(f"{axis_name} (N m)", fontsize=8)
        axes[2][col].set_xlabel("t (s)", fontsize=8)
        for row in range(3):
            axes[row][col].tick_params(labelsize=7)
    axes[0][0].set_ylabel("tracking error (mm)", fontsize=8)
    fig.suptitle(
        f"Paper circle from rest, first {seconds:g} s: optimal open-loop torques (black) "
        "against the best policy",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def plot_profiles(profiles: dict, conditions):
    """Performance profiles of the verdict: one panel per (env, period) and condition, the
    fraction of each family's runs whose RMS error is below the threshold."""
    from .verdict import THRESHOLDS

    cells = sorted({(e, dt) for e, dt, _, _ in profiles})
    if not cells:
        return None
    fig, axes = plotting.figure(
        len(cells),
        len(conditions),
        figsize=(2.6 * len(conditions), 2.3 * len(cells)),
        squeeze=False,
    )
    for row, (env_id, dt) in enumerate(cells):
        for col, cond in enumerate(conditions):
            ax = axes[row][col]
            for (e, d, c, family), fraction in profiles.items():
                if (e, d, c) == (env_id, dt, cond):
                    ax.plot(1000 * THRESHOLDS, fraction, lw=1, color=_color(family), label=family)
            ax.set_xscale("log")
            ax.set_ylim(0, 1.02)
            ax.tick_params(labelsize=6)
            if row == 0:
                ax.set_title(cond, fontsize=8)
            if col == 0:
                ax.set_ylabel(
                    f"{env_id.replace('SphereRoll-', '')} {dt:g} s\nruns below", fontsize=7
                )
            if row == len(cells) - 1:
                ax.set_xlabel("RMS error threshold (mm)", fontsize=7)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
