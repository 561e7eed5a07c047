"""The reproduction's metrics, the paper's claims checked on them, and ``metrics.md``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from baselines.metrics import step_metrics, summarize

from ..common import reports
from .cases import LQR_PERIODS, PERIODS, V1_STEP_2D, Case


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


def fmt_csv(v):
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
    claims = (
        ["holds" if ok else "**does not hold**", text, detail] for text, ok, detail in checks(rows)
    )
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
        reports.markdown_grid(["", "check", "measured"], claims),
        "",
        "## The paper's controllers on the corrected model (SphereRoll-v1)",
        "",
        reports.markdown_grid(["controller", "measured"], v1_observations(rows)),
    ]
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(case.group, []).append(case)
    for group, members in groups.items():
        cols = STEP_TABLE if members[0].kind == "step" else CIRCLE_TABLE
        body = (
            [reports.fmt_fixed(rows[c.key].get(col, math.nan)) for col in cols] for c in members
        )
        lines += ["", f"## {group}", "", reports.markdown_grid(cols, body)]
    lines += ["", f"{len(cases)} runs in {elapsed:.0f} s."]
    path.write_text("\n".join(lines) + "\n")
