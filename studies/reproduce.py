"""Reproduce the paper's Section V (Figs. 4, 8-19) and the same cases on the corrected model.

``python -m studies.reproduce --out DIR`` (default ``runs/reproduce``; the docs' figures are
``--out docs/reproduce``) writes PNG figures,
``metrics.csv`` and ``metrics.md``. About a minute on two cores.

All runs use the env at a 1 ms control step (RK4 at 1 ms) and simulate a slower controller by
sample and hold (:func:`baselines.rollout` with ``hold``): physically the same as the env at the
longer ``control_dt`` (same RK4 steps, same held torques), but the error is also recorded
between the controller's samples, so metrics at 0.1 s and 0.15 s sampling are not flattered by
looking only at the sampling instants.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from baselines import LQR, ComputedTorquePD, FuzzyPD
from baselines.metrics import rollout, step_metrics, summarize
from sphere_env.cli import HelpFormatter
from sphere_env.dynamics import GROUND_SIGNS
from sphere_env.params import SphereParams
from sphere_env.trajectories import PAPER_CIRCLE, Step

from . import reports

__all__ = ["main", "run_cases", "build_cases", "Case"]

BASE_DT = 0.001  # env control step; slower controllers by sample and hold
PERIODS = (0.001, 0.1, 0.15)  # the paper's sampling periods for curvilinear paths
LQR_PERIODS = (0.01, 0.1, 0.15)
R = SphereParams().radius  # the paper's robot
CIRCLE = PAPER_CIRCLE
V1_STEP_2D = (0.3, -0.2)  # LQR acceptance: a step of a few tens of cm in both axes


@dataclasses.dataclass
class Case:
    """One closed-loop run."""

    key: str
    group: str
    env_id: str
    controller: Callable[[], object]
    controller_name: str
    controller_model: str
    task: object
    period: float
    episode_time: float
    kind: str  # "step" or "circle"
    options: dict | None = None

    @property
    def plant(self) -> str:
        return "paper (v0)" if self.env_id == "SphereRoll-v0" else "rolling (v1)"


def _theta_step(model: str) -> Step:
    """A 1 rad step of theta: R along ground y (``y = sign_y R theta``)."""
    return Step((0.0, GROUND_SIGNS[model][1] * R))


def _matched_start(model: str) -> dict:
    """Start on the circle with the path's velocity (pendulums hanging, at rest relative)."""
    p, v, _ = CIRCLE(0.0)
    gx, gy = GROUND_SIGNS[model]
    theta, phi = p[1] / (gy * R), p[0] / (gx * R)
    dtheta, dphi = v[1] / (gy * R), v[0] / (gx * R)
    return {"initial_state": [theta, theta, phi, phi, dtheta, dtheta, dphi, dphi]}


def build_cases() -> list[Case]:
    cases: list[Case] = []
    v0, v1 = "SphereRoll-v0", "SphereRoll-v1"

    def pd(kp, kv, model="paper"):
        return lambda: ComputedTorquePD(kp, kv, model=model)

    # Figs. 8-11: PD step responses on the printed model, 1 ms sampling.
    gains = sorted(
        {(kp, 1.0) for kp in (0.5, 1.0, 2.0, 4.0)} | {(1.0, kv) for kv in (0.5, 0.8, 1.5, 2.0)}
    )
    for kp, kv in gains:
        cases.append(
            Case(
                f"v0_step_pd_kp{kp:g}_kv{kv:g}",
                "v0 step",
                v0,
                pd(kp, kv),
                f"PD Kp={kp:g} Kv={kv:g}",
                "paper",
                _theta_step("paper"),
                BASE_DT,
                15.0,
                "step",
            )
        )
    # Figs. 12-13: fuzzy PD.
    cases.append(
        Case(
            "v0_step_fuzzy",
            "v0 step",
            v0,
            FuzzyPD,
            "PD-fuzzy",
            "paper",
            _theta_step("paper"),
            BASE_DT,
            15.0,
            "step",
        )
    )
    # Figs. 14-19: the circle at three sampling periods, from rest (the env's start) and
    # started on the path at its velocity.
    for start, options in (("rest", None), ("matched", _matched_start("paper"))):
        for name, factory in (("pd", pd(1.0, 1.0)), ("fuzzy", FuzzyPD)):
            label = "PD Kp=1 Kv=1" if name == "pd" else "PD-fuzzy"
            for period in PERIODS:
                cases.append(
                    Case(
                        f"v0_circle_{start}_{name}_{period:g}",
                        f"v0 circle ({start})",
                        v0,
                        factory,
                        label,
                        "paper",
                        CIRCLE,
                        period,
                        20.0,
                        "circle",
                        options,
                    )
                )
    # The corrected model: the paper's controllers (with the corrected model, and as designed on
    # the printed model) and LQR.
    for name, factory, label, model in (
        ("pd", pd(1.0, 1.0, "rolling"), "PD Kp=1 Kv=1", "rolling"),
        ("fuzzy", lambda: FuzzyPD(model="rolling"), "PD-fuzzy", "rolling"),
        ("pd_printed", pd(1.0, 1.0, "paper"), "PD Kp=1 Kv=1", "paper"),
    ):
        cases.append(
            Case(
                f"v1_step_{name}",
                "v1 step",
                v1,
                factory,
                label,
                model,
                _theta_step("rolling"),
                BASE_DT,
                10.0,
                "step",
            )
        )
        for period in PERIODS:
            if name == "pd_printed" and period != BASE_DT:
                continue
            cases.append(
                Case(
                    f"v1_circle_{name}_{period:g}",
                    "v1 circle (rest)",
                    v1,
                    factory,
                    label,
                    model,
                    CIRCLE,
                    period,
                    20.0,
                    "circle",
                )
            )
    lqr_runs = (
        ("v1_step_lqr", "v1 step", _theta_step("rolling"), 10.0, "step"),
        ("v1_step2d_lqr", "v1 step, both axes", Step(V1_STEP_2D), 6.0, "step"),
        ("v1_circle_lqr", "v1 circle (rest)", CIRCLE, 20.0, "circle"),
    )
    for period in LQR_PERIODS:
        for key, group, task, seconds, kind in lqr_runs:
            cases.append(
                Case(f"{key}_{period:g}", group, v1, lambda p=period: LQR(p), "LQR", "rolling",
                     task, period, seconds, kind)
            )  # fmt: skip
    # LQR on the printed model, for comparison.
    for period in LQR_PERIODS:
        cases.append(
            Case(
                f"v0_circle_rest_lqr_{period:g}",
                "v0 circle (rest)",
                v0,
                lambda p=period: LQR(p, model="paper"),
                "LQR",
                "paper",
                CIRCLE,
                period,
                20.0,
                "circle",
            )
        )
    return cases


def run_case(case: Case) -> dict:
    env = gym.make(case.env_id, task=case.task, control_dt=BASE_DT, episode_time=case.episode_time)
    rec = rollout(
        env, case.controller(), seed=0, options=case.options, hold=round(case.period / BASE_DT)
    )
    env.close()
    return rec


def run_cases(cases, progress: bool = True) -> dict:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is part of the [rl] extra
        tqdm = None
    out = {}
    it = tqdm(cases, desc="reproduce", unit="run") if (progress and tqdm) else cases
    for case in it:
        if tqdm and progress:
            it.set_postfix_str(case.key)
        out[case.key] = run_case(case)
    return out


def _step_target(case: Case):
    return np.asarray(case.task.target)


def case_metrics(case: Case, rec: dict) -> dict:
    row = {
        "case": case.key,
        "group": case.group,
        "plant": case.plant,
        "controller": case.controller_name,
        "controller_model": case.controller_model,
        "sampling_s": case.period,
    }
    summary = summarize(rec)
    t = rec["time"]
    if case.kind == "step":
        target = _step_target(case)
        axes = [a for a in (0, 1) if target[a] != 0.0]
        worst = {}
        for axis in axes:
            m = step_metrics(t, rec["position"][:, axis], final_value=target[axis])
            for k in ("rise_time", "overshoot", "settling_time", "undershoot"):
                v = m[k]
                if k not in worst or not (v <= worst[k]):  # max, NaN wins (never settled)
                    worst[k] = v
        row.update(worst)
        still = [a for a in (0, 1) if target[a] == 0.0]
        row["other_axis_max_m"] = (
            float(np.max(np.abs(rec["position"][:, still]))) if still else math.nan
        )
        row["final_error_m"] = float(rec["tracking_error"][-1])
    else:
        late = t >= 10.0
        # "not reached" for runs shorter than 10 s, rather than numpy's mean-of-nothing warning
        row["rms_late_m"] = (
            float(np.sqrt(np.mean(rec["tracking_error"][late] ** 2))) if late.any() else math.nan
        )
        row["final_error_m"] = float(rec["tracking_error"][-1])
    row.update(summary)
    return row


COLUMNS = (
    "case group plant controller controller_model sampling_s rise_time overshoot "
    "settling_time undershoot other_axis_max_m rms_error max_error rms_late_m final_error_m "
    "peak_torque effort saturated_fraction"
).split()


# columns of the markdown tables of step and circle runs
STEP_TABLE = (
    "controller controller_model sampling_s rise_time overshoot settling_time undershoot "
    "other_axis_max_m final_error_m peak_torque effort saturated_fraction"
).split()
CIRCLE_TABLE = (
    "controller controller_model sampling_s rms_error max_error rms_late_m final_error_m "
    "peak_torque effort saturated_fraction"
).split()


def _fmt_csv(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


def checks(rows: dict) -> list[tuple[str, bool, str]]:
    """The paper's claims and the reproduction's own checks, evaluated on the measured rows."""
    out = []
    pd, fz = rows["v0_step_pd_kp1_kv1"], rows["v0_step_fuzzy"]
    out.append(
        (
            "v0 PD Kp=Kv=1, 1 rad step at 1 ms: overshoot 16.3 +- 0.5 %, settling 8.1 +- 0.3 s, "
            "other axis still",
            abs(pd["overshoot"] - 16.3) <= 0.5
            and abs(pd["settling_time"] - 8.1) <= 0.3
            and pd["other_axis_max_m"] < 1e-12,
            f"overshoot {pd['overshoot']:.2f} %, settling {pd['settling_time']:.3f} s, other axis "
            f"{pd['other_axis_max_m']:.1e} m",
        )
    )
    out.append(
        (
            "v0 PD-fuzzy: smaller rise time, overshoot and settling than PD; settles < 7 s; "
            "torque <= 2.5 N m",
            fz["rise_time"] < pd["rise_time"]
            and fz["overshoot"] < pd["overshoot"]
            and fz["settling_time"] < min(pd["settling_time"], 7.0)
            and fz["peak_torque"] <= 2.5,
            f"rise {fz['rise_time']:.3f} vs {pd['rise_time']:.3f} s, overshoot "
            f"{fz['overshoot']:.2f} vs {pd['overshoot']:.2f} %, settling {fz['settling_time']:.3f} "
            f"vs {pd['settling_time']:.3f} s, peak torque {fz['peak_torque']:.3f} N m",
        )
    )
    out.append(
        (
            "v0 PD-fuzzy 'reduces the total required torque' (Sec. V.A): "
            "effort integral below PD's",
            fz["effort"] < pd["effort"],
            f"effort {fz['effort']:.4f} vs {pd['effort']:.4f} N^2 m^2 s; "
            f"peak {fz['peak_torque']:.3f} vs {pd['peak_torque']:.3f} N m",
        )
    )
    for start in ("rest", "matched"):
        pdr = [rows[f"v0_circle_{start}_pd_{p:g}"]["rms_error"] for p in PERIODS]
        fzr = [rows[f"v0_circle_{start}_fuzzy_{p:g}"]["rms_error"] for p in PERIODS]
        out.append(
            (
                f"v0 circle ({start} start): RMS error grows with the sampling period, both "
                "controllers",
                pdr[0] < pdr[1] < pdr[2] and fzr[0] < fzr[1] < fzr[2],
                "PD "
                + " / ".join(f"{1e3 * v:.2f}" for v in pdr)
                + " mm, fuzzy "
                + " / ".join(f"{1e3 * v:.2f}" for v in fzr)
                + " mm at 0.001 / 0.1 / 0.15 s",
            )
        )
        out.append(
            (
                f"v0 circle ({start} start): PD-fuzzy at least as good as PD at each period",
                all(f <= p for f, p in zip(fzr, pdr, strict=True)),
                "fuzzy / PD RMS ratio "
                + " / ".join(f"{f / p:.2f}" for f, p in zip(fzr, pdr, strict=True)),
            )
        )
    for p in LQR_PERIODS:
        r = rows[f"v1_step2d_lqr_{p:g}"]
        out.append(
            (
                f"v1 LQR, step {V1_STEP_2D} m at {p:g} s: settles < 2.5 s, overshoot < 5 %, "
                "torque within limit (both axes)",
                r["settling_time"] < 2.5 and r["overshoot"] < 5.0 and r["peak_torque"] <= 2.5,
                f"settling {r['settling_time']:.3f} s, overshoot {r['overshoot']:.2f} %, "
                f"undershoot {r['undershoot']:.2f} %, peak torque {r['peak_torque']:.3f} N m, "
                f"saturated {100 * r['saturated_fraction']:.1f} % of the time",
            )
        )
    return out


def v1_observations(rows: dict) -> list[tuple[str, str]]:
    """What the paper's controllers do on the corrected model (measured, not a pass/fail)."""
    out = []
    for name in ("pd", "fuzzy", "pd_printed"):
        model = "printed-model" if name == "pd_printed" else "corrected-model"
        label = "PD-fuzzy" if name == "fuzzy" else "PD Kp=Kv=1"
        step = rows[f"v1_step_{name}"]
        circle = rows[f"v1_circle_{name}_0.001"]
        settled = "settles" if not math.isnan(step["settling_time"]) else "never settles"
        out.append(
            (
                f"paper's {label}, {model} linearization, 1 ms",
                f"1 rad step: {settled}, error {step['final_error_m']:.2f} m after 10 s, torque "
                f"saturated {100 * step['saturated_fraction']:.0f} % of the time; circle: error "
                f"{circle['final_error_m']:.1f} m after 20 s",
            )
        )
    return out


def write_markdown(cases, rows: dict, path: Path, elapsed: float) -> None:
    lines = [
        "# Reproduction of Section V: metrics",
        "",
        "Written by `python -m studies.reproduce`. Times in s, overshoot and undershoot "
        "in % of the step, errors in m, torque in N m, effort = integral of tau^2 dt "
        "(both axes, N^2 m^2 s). Step metrics are those of python-control's `step_info` "
        "relative to the commanded step (the worse axis for a two-axis step); `-` means "
        "never settled. `rms_late` is the RMS error over t >= 10 s.",
        "",
        "## Claims and acceptance",
        "",
        "| | check | measured |",
        "|---|---|---|",
    ]
    for text, ok, detail in checks(rows):
        lines.append(f"| {'holds' if ok else '**does not hold**'} | {text} | {detail} |")
    lines += [
        "",
        "## The paper's controllers on the corrected model (SphereRoll-v1)",
        "",
        "| controller | measured |",
        "|---|---|",
    ]
    for text, detail in v1_observations(rows):
        lines.append(f"| {text} | {detail} |")
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(case.group, []).append(case)
    for group, members in groups.items():
        kind = members[0].kind
        lines += ["", f"## {group}", ""]
        cols = STEP_TABLE if kind == "step" else CIRCLE_TABLE
        lines.append("| " + " | ".join(cols) + " |")
        lines.append("|" + "---|" * len(cols))
        for case in members:
            row = rows[case.key]
            cells = (reports.fmt_fixed(row.get(c, math.nan)) for c in cols)
            lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"{len(cases)} runs in {elapsed:.0f} s."]
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m studies.reproduce",
        description="Reproduce the paper's Section V and the corrected-model comparison.",
    )
    parser.add_argument("--out", default="runs/reproduce", help="output directory")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-figures", action="store_true", help="metrics only")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    cases = build_cases()
    records = run_cases(cases, progress=not args.no_progress)
    rows = {c.key: case_metrics(c, records[c.key]) for c in cases}
    elapsed = time.perf_counter() - start
    reports.write_csv(out / "metrics.csv", [rows[c.key] for c in cases], COLUMNS, _fmt_csv)
    write_markdown(cases, rows, out / "metrics.md", elapsed)
    if args.no_figures:
        figures = []
    else:
        from .reproduce_figures import make_figures

        figures = make_figures(records, out)
    total = time.perf_counter() - start
    for text, ok, detail in checks(rows):
        print(f"[{'holds' if ok else 'DOES NOT HOLD'}] {text}: {detail}")
    for text, detail in v1_observations(rows):
        print(f"[v1] {text}: {detail}")
    print(f"wrote {len(figures)} figures, metrics.csv and metrics.md to {out} in {total:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
